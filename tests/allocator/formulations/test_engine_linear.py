"""Per-row bounds (N, n) and a linear term c (min ½ FᵀWF + cᵀF) through every solver of the bounded QP.

Independent solve: cvxpy with Clarabel, written here (phase 1 min ‖√a ⊙ (G F − T)‖² over the box; phase 2
min ½ FᵀWF + cᵀF on G F = τ*), compared with the engine (kernel, reference fallback), the reference and
the third-party backends on seeded sets: attainable, unattainable and pinned rows, right and left eye,
6 and 12 muscles. The certificate is checked to reject an answer that ignores c. No timing here.
"""

from __future__ import annotations

import numpy as np
import pytest

from allocator import EyeModel
from allocator._certify import THRESHOLDS, certify_rows
from allocator._compiled import component_major
from allocator.formulations._qp_backends import available_backends
from allocator.formulations._qp_kernel import CONVERGED, newton_kernel, qp_row, row_work_size
from allocator.formulations._qp_problem import BoundedQP
from allocator.formulations._qp_reference import reference_row
from allocator.formulations._qp_solve import solve_problem, statuses


def seeded(eye: str, n: int, N: int = 60, seed: int = 0, pinned: bool = True) -> BoundedQP:
    """N rows at random gazes: per-row bounds (some pinned), c ≠ 0, a third of the torques unattainable."""
    rng = np.random.default_rng(seed + 100 * n + (eye == "left"))
    model = EyeModel.default().mirrored() if eye == "left" else EyeModel.default()
    gz = rng.uniform(-30, 30, size=(N, 2))
    G = model.moment_matrix(gz)
    if n == 12:  # a second set of six columns (another gaze's, scaled): 12 columns in general position
        G = np.concatenate([G, 0.7 * model.moment_matrix(gz[::-1] * 0.5)], axis=2)
    l = rng.uniform(0, 0.3, (N, n)) * (rng.uniform(size=(N, n)) < 0.5)
    u = l + rng.uniform(0.2, 1.5, (N, n))
    if pinned:
        u[::5, 1] = l[::5, 1]
        u[::9, 4] = l[::9, 4]
    c = rng.normal(size=(N, n)) * 0.5
    w = rng.uniform(0.5, 2.0, n)
    T = np.einsum("Nik,Nk->Ni", G, rng.uniform(l, u))
    T[::3] *= 4.0  # most of these are beyond the attainable set
    return BoundedQP(G, T, w, l, u, np.array([1.0, 2.0, 0.5]), linear=c)


def cvxpy_row(G, T, w, l, u, a, c, tol):
    """The lexicographic problem by cvxpy + Clarabel, independent of the allocator's code."""
    import cvxpy as cp

    n = w.size
    x = cp.Variable(n)
    kw = dict(solver=cp.CLARABEL, tol_feas=1e-12, tol_gap_abs=1e-12, tol_gap_rel=1e-12)
    sa = np.sqrt(a)
    cp.Problem(cp.Minimize(cp.sum_squares(sa[:, None] * G @ x - sa * T)), [x >= l, x <= u]).solve(**kw)
    tau = G @ x.value
    att = np.linalg.norm(tau - T) <= tol
    target = T if att else tau
    y = cp.Variable(n)
    cp.Problem(cp.Minimize(0.5 * cp.sum(cp.multiply(w, cp.square(y))) + c @ y),
               [G @ y == target, y >= l, y <= u]).solve(**kw)
    return np.asarray(y.value), bool(att)


CASES = [("right", 6), ("left", 6), ("right", 12), ("left", 12)]


@pytest.mark.parametrize("eye,n", CASES)
def test_engine_equals_independent_cvxpy(eye, n):
    qp = seeded(eye, n, N=45)
    sol = solve_problem(qp)
    st = statuses(sol)
    assert "solver_error" not in set(st)
    assert {"optimal", "unattainable"} <= set(st)  # both kinds are exercised
    assert np.any(qp.lower == qp.upper)
    for i in range(qp.n_rows):
        x, att = cvxpy_row(qp.G_row(i), qp.T[i], qp.weights, qp.lower_row(i), qp.upper_row(i), qp.axis_weights,
                           qp.linear_row(i), float(qp.torque_tol[i]))
        assert (st[i] == "optimal") == att, i
        np.testing.assert_allclose(sol.forces[i], x, atol=2e-6, rtol=0, err_msg=f"row {i}")
    # the attainable rows are the kernel's
    assert set(sol.backend[st == "optimal"]) == {"dual_newton"}


@pytest.mark.parametrize("eye,n", CASES[:3])
def test_reference_and_backends_agree_with_the_engine(eye, n):
    qp = seeded(eye, n, N=18, seed=3)
    eng = solve_problem(qp)
    for i in range(qp.n_rows):
        x, att, _ = reference_row(qp, i)
        np.testing.assert_allclose(x, eng.forces[i], atol=2e-6, rtol=0)
        assert att == eng.attainable[i]
    for be in [b for b in available_backends() if b in ("clarabel", "cvxpy", "daqp")]:
        other = solve_problem(qp, backend=be)
        assert np.all(other.solved)
        np.testing.assert_allclose(other.forces, eng.forces, atol=2e-5, rtol=0, err_msg=be)
        np.testing.assert_array_equal(other.attainable, eng.attainable)


def test_certificate_uses_the_linear_term():
    qp = seeded("right", 6, N=30, seed=5, pinned=False)
    sol = solve_problem(qp)
    cert, att, ok = certify_rows(qp.G, qp.T, sol.forces, qp.weights, qp.lower, qp.upper, qp.axis_weights,
                                 qp.torque_tol, 1e-9, linear=qp.linear)
    assert np.all(ok) and np.all(cert <= THRESHOLDS.kkt)
    # the same forces judged as answers of the problem without c: stationarity W F − Gᵀν − μ = 0 fails
    # on the attainable rows with a free muscle
    _, _, ok0 = certify_rows(qp.G, qp.T, sol.forces, qp.weights, qp.lower, qp.upper, qp.axis_weights,
                             qp.torque_tol, 1e-9)
    assert np.count_nonzero(~ok0 & att) >= 10
    # and the least-effort answer (c ignored) is not certified for the problem with c
    plain = solve_problem(BoundedQP(qp.G, qp.T, qp.weights, qp.lower, qp.upper, qp.axis_weights))
    _, _, ok1 = certify_rows(qp.G, qp.T, plain.forces, qp.weights, qp.lower, qp.upper, qp.axis_weights,
                             qp.torque_tol, 1e-9, linear=qp.linear)
    assert np.count_nonzero(~ok1 & att) >= 10


def test_shared_bounds_and_zero_linear_term_are_the_old_problem():
    """Backwards compatible: (n,) bounds, per-row copies of them and c = 0 give the same answer."""
    q = seeded("right", 6, N=40, seed=7, pinned=False)
    l, u = q.lower[0], q.upper[0]
    base = BoundedQP(q.G, q.T, q.weights, l, u, q.axis_weights)
    rows = BoundedQP(q.G, q.T, q.weights, np.tile(l, (40, 1)), np.tile(u, (40, 1)), q.axis_weights,
                     linear=np.zeros((40, 6)))
    assert not base.extended and rows.per_row_bounds and rows.linear is None
    a, b = solve_problem(base), solve_problem(rows)
    np.testing.assert_allclose(b.forces, a.forces, atol=1e-9, rtol=0)
    np.testing.assert_array_equal(statuses(a), statuses(b))


def test_shapes_are_checked():
    q = seeded("right", 6, N=4)
    with pytest.raises(ValueError, match="linear"):
        BoundedQP(q.G, q.T, q.weights, q.lower, q.upper, q.axis_weights, linear=np.zeros((3, 6)))
    with pytest.raises(ValueError, match="lower"):
        BoundedQP(q.G, q.T, q.weights, np.zeros(5), q.upper, q.axis_weights)


def _causal_loop():
    from numba import njit

    @njit
    def loop(G, T, w, l, u, c, target, accept, F, res, code, work):
        """A compiled causal loop of the kind the temporal strategy runs: row t's bounds from F[t−1]."""
        n = w.size
        nu = np.zeros(3)
        lt, ut = np.empty(n), np.empty(n)
        for t in range(T.shape[0]):
            for i in range(n):
                lt[i] = l[i] if t == 0 else max(l[i], F[t - 1, i] - 0.2)
                ut[i] = u[i] if t == 0 else min(u[i], F[t - 1, i] + 0.2)
            res[t], code[t] = qp_row(G, t, T[t], w, lt, ut, c[t], target[t], accept[t], 40, True, nu, t > 0,
                                     F[t], work)

    return loop


def test_njit_row_solve_in_a_compiled_loop():
    """qp_row called from numba code with per-row bounds and a warm start equals the batched kernel."""
    rng = np.random.default_rng(9)
    model = EyeModel.default()
    N = 80
    gz = np.cumsum(rng.normal(size=(N, 2)), axis=0)  # a smooth gaze path
    G = model.moment_matrix(gz)
    n = 6
    Fpath = np.clip(np.cumsum(rng.normal(scale=0.05, size=(N, n)), axis=0) + 0.6, 0.05, 1.4)
    T = np.einsum("Nik,Nk->Ni", G, Fpath)
    w, l, u = np.ones(n), np.zeros(n), np.full(n, 1.471)
    c = -0.1 * np.ones((N, n))
    target = 1e-9 * np.linalg.norm(T, axis=1)
    accept = 1e-9 * (1 + np.linalg.norm(T, axis=1))
    F, res, code = np.empty((N, n)), np.empty(N), np.empty(N, dtype=np.int8)
    _causal_loop()(component_major(G), T, w, l, u, c, target, accept, F, res, code, np.empty(row_work_size(n)))
    assert np.all(code == CONVERGED)
    # the same rows, bounds rebuilt from the loop's answers, through the batched kernel (no warm start)
    L = np.vstack([l, np.maximum(l, F[:-1] - 0.2)])
    U = np.vstack([u, np.minimum(u, F[:-1] + 0.2)])
    Fk, rk, ck = newton_kernel(G, T, w, L, U, target, accept, 40, True, c)
    assert np.all(ck == CONVERGED)
    np.testing.assert_allclose(F, Fk, atol=1e-9, rtol=0)
    cert, att, ok = certify_rows(G, T, F, w, L, U, np.ones(3), accept, 1e-9, linear=c)
    assert np.all(ok) and np.all(att)
