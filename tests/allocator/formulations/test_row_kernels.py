"""The compiled row kernels against independent solvers and numpy forms (no timing).

``_qp_kernel`` (the per-row dual Newton solve the engine and the fast path run) against daqp and a
solver-free KKT check; its facet margin against the zonotope's vectorised margin (its rank-deficient
directions and exact line search: ``test_engine_parts.py``); ``_diagnostics`` against the
diagnostics computed directly from their definitions.
"""

import numpy as np
import pytest

from allocator.formulations._diagnostics import row_diagnostics
from allocator._compiled import component_major, readonly
from allocator.formulations._qp_kernel import CONVERGED, GAVE_UP, OUTSIDE, _margin_outside, newton_kernel, newton_one
from tests.allocator.formulations.zonotope_reference import Zonotope
from allocator.solvers import solve_row_with
from tests.allocator.kkt_reference import stationarity_error

UPPER = 1.471

BOUNDS = {
    "default": (np.ones(6), np.zeros(6), np.full(6, UPPER)),
    "weights": (np.array([1.0, 2.0, 0.5, 1.0, 3.0, 0.25]), np.zeros(6), np.full(6, UPPER)),
    "pinned": (np.ones(6), np.array([0.0, 0.0, 0.0, 0.0, 0.3, 0.0]), np.array([UPPER, UPPER, UPPER, UPPER, 0.3, UPPER])),
    "lower": (np.ones(6), np.full(6, 0.05), np.full(6, UPPER)),
}


def _rows(model, seed, N=400, eye="right", outside=0.0, at_bounds=0.5):
    """Per-row G at random gazes and attainable torques G F (F partly at its bounds, so the optimal free
    sets include rank-deficient ones), a share ``outside`` of them far outside the attainable set."""
    m = model if eye == "right" else model.mirrored()
    rng = np.random.default_rng(seed)
    gz = rng.uniform(-40, 40, size=(N, 2))
    G = np.ascontiguousarray(m.moment_matrix(gz))
    F = rng.uniform(0, UPPER, size=(N, 6))
    pick = rng.uniform(size=(N, 6)) < at_bounds
    F[pick] = np.where(rng.uniform(size=pick.sum()) < 0.5, 0.0, UPPER)
    T = np.einsum("Nak,Nk->Na", G, F)
    far = rng.uniform(size=N) < outside
    d = rng.normal(size=(N, 3))
    T[far] = d[far] / np.linalg.norm(d[far], axis=1, keepdims=True) * 200.0
    return G, T, far


def _targets(T, tol=1e-9):
    tn = np.linalg.norm(T, axis=1)
    return tol * tn, tol * (1 + tn)


@pytest.mark.parametrize("eye", ["right", "left"])
@pytest.mark.parametrize("case", sorted(BOUNDS))
def test_kernel_equals_daqp(model, case, eye):
    w, l, u = BOUNDS[case]
    G, T, _ = _rows(model, 7 + len(case), eye=eye)
    if case != "default":
        # The clipped forces keep T attainable under these bounds.
        F = np.clip(np.random.default_rng(3).uniform(0, UPPER, size=(len(T), 6)), l, u)
        T = np.einsum("Nak,Nk->Na", G, F)
    tgt, acc = _targets(T)
    Fk, res, code = newton_kernel(G, T, w, l, u, tgt, acc, 40, True)
    assert (code == CONVERGED).mean() > 0.98, np.bincount(code)
    ok = code == CONVERGED
    assert np.all(res[ok] <= np.maximum(tgt[ok], acc[ok]))
    assert np.all((Fk[ok] >= l - 1e-15) & (Fk[ok] <= u + 1e-15))
    # An independent solver on a subset, and the solver-free KKT check.
    daqp = solve_row_with("daqp")
    for i in np.flatnonzero(ok)[:40]:
        x, _ = daqp(G[i], T[i], w, l, u, np.ones(3), float(acc[i]))
        np.testing.assert_allclose(Fk[i], x, atol=1e-8, rtol=0)
        assert stationarity_error(G[i], Fk[i], w, l, u) < 1e-9


def test_kernel_flags_unattainable_rows_and_hands_back_no_attainable_row(model):
    G, T, far = _rows(model, 21, N=600, outside=0.2)
    w, l, u = BOUNDS["default"]
    tgt, acc = _targets(T)
    F, res, code = newton_kernel(G, T, w, l, u, tgt, acc, 40, True)
    # Every far torque is proven outside (by the separating multiplier or the facet margin) and no
    # attainable one is.
    assert np.all(code[far] == OUTSIDE)
    assert np.all(code[~far] == CONVERGED)
    z = Zonotope(np.ascontiguousarray(np.transpose(G[far], (1, 2, 0))), l, u, np.ones(3))
    assert np.all(z.margin(np.ascontiguousarray(T[far].T)) > acc[far])
    # Without the separation test a far row cannot converge: it reaches the iteration limit.
    _, _, code2 = newton_kernel(G[far][:20], T[far][:20], w, l, u, tgt[far][:20], acc[far][:20], 40, False)
    assert np.all(code2 == GAVE_UP)


def test_shared_G_and_thread_split_give_the_same_rows(model, monkeypatch):
    from allocator.formulations._qp_engine import _kernel_rows
    from allocator.formulations._qp_problem import BoundedQP

    G, T, _ = _rows(model, 5, N=20000)
    w, l, u = BOUNDS["default"]
    tgt, acc = _targets(T)
    qp = BoundedQP(G, T, w, l, u, np.ones(3))
    one = _kernel_rows(G, T, qp, tgt, acc, 40)
    monkeypatch.setenv("ALLOCATOR_THREADS", "2")
    two = _kernel_rows(G, T, qp, tgt, acc, 40)
    for a, b in zip(one, two):
        np.testing.assert_array_equal(a, b)
    # One shared G (1, 3, n) is the same as that G repeated per row.
    G0 = model.moment_matrix()
    shared = newton_kernel(G0[None], T[:500], w, l, u, tgt[:500], acc[:500], 40, False)
    per_row = newton_kernel(np.repeat(G0[None], 500, axis=0), T[:500], w, l, u, tgt[:500], acc[:500], 40, False)
    for a, b in zip(shared, per_row):
        np.testing.assert_array_equal(a, b)


def test_single_row_entry_is_the_batch_kernel(model):
    G, T, _ = _rows(model, 9, N=50, outside=0.2)
    w, l, u = (readonly(x) for x in BOUNDS["weights"])
    tgt, acc = _targets(T)
    F, res, code = newton_kernel(G, T, w, l, u, tgt, acc, 40, True)
    for i in range(len(T)):
        f1, r1, c1 = newton_one(component_major(G[i][None]), tuple(T[i]), w, l, u, float(tgt[i]), float(acc[i]))
        assert c1 == code[i]
        if c1 == CONVERGED:
            np.testing.assert_array_equal(f1, F[i])
            assert r1 == res[i]


def _sym6(J):
    return J[0, 0], J[0, 1], J[0, 2], J[1, 1], J[1, 2], J[2, 2]


def test_row_margin_equals_zonotope_margin(model):
    G, T, far = _rows(model, 17, N=300, outside=0.3)
    w, l, u = BOUNDS["pinned"]
    Gc = component_major(G)
    for i in range(len(T)):
        z = Zonotope(G[i], l, u, np.ones(3))
        expect = bool((z.margin(T[i][:, None])[0] > 1e-6) & bool(np.all(z.full_rank)))
        assert _margin_outside(Gc, i, T[i], l, u, 1e-6) == expect


def _reference_diagnostics(G, F, T, lam, w, lo, hi, tol):
    """The diagnostics from their definitions, row by row (SVD pseudo-inverse for the projector)."""
    out = {k: [] for k in ("produced", "null", "gross", "objective", "bound")}
    for k in range(len(F)):
        g = G[0] if G.shape[0] == 1 else G[k]
        p = g @ F[k]
        out["produced"].append(p)
        out["null"].append(F[k] - np.linalg.pinv(g) @ (g @ F[k]))
        out["gross"].append(np.sum(np.linalg.norm(g, axis=0) * np.abs(F[k])))
        out["objective"].append(np.sum(w * F[k] ** 2))
        code = np.zeros(F.shape[1], dtype=int)
        for i, f in enumerate(F[k]):
            code[i] = 2 if abs(f - hi[i]) <= tol else (1 if abs(f - lo[i]) <= tol else 0)
            code[i] = 3 if f < lo[i] - tol else code[i]
            code[i] = 4 if f > hi[i] + tol else code[i]
        out["bound"].append(code)
    return {k: np.array(v) for k, v in out.items()}


@pytest.mark.parametrize("shared", [True, False])
def test_diagnostics_kernel_equals_definitions(model, shared):
    rng = np.random.default_rng(31)
    N = 120
    G, T, _ = _rows(model, 31, N=N)
    if shared:
        G = model.moment_matrix()[None]
    else:
        # An ill-conditioned GGᵀ (two muscles only, rank 2) takes the SVD branch.
        G = G.copy()
        G[5, :, 2:] = 0.0
    w, lo, hi = BOUNDS["weights"][0], np.full(6, 0.05), np.full(6, UPPER)
    F = rng.uniform(-0.1, UPPER + 0.1, size=(N, 6))
    F[:, 0] = 0.05  # at lower
    F[:, 1] = UPPER  # at upper
    lam = np.asarray(model.lam, dtype=float)
    d = row_diagnostics(G, F, T, lam, w, lo, hi, 1e-9)
    ref = _reference_diagnostics(G, F, T, lam, w, lo, hi, 1e-9)
    np.testing.assert_allclose(d.produced, ref["produced"], atol=1e-12, rtol=0)
    np.testing.assert_allclose(d.residual, T - ref["produced"], atol=1e-12, rtol=0)
    np.testing.assert_allclose(d.residual_norm, np.linalg.norm(T - ref["produced"], axis=1), atol=1e-12, rtol=0)
    np.testing.assert_allclose(d.null, ref["null"], atol=1e-11, rtol=0)
    np.testing.assert_allclose(d.internal, np.linalg.norm(ref["null"], axis=1), atol=1e-11, rtol=0)
    co = np.maximum(ref["gross"] - np.linalg.norm(ref["produced"], axis=1), 0)
    np.testing.assert_allclose(d.co, co, atol=1e-12, rtol=0)
    np.testing.assert_allclose(d.co_idx, np.where(ref["gross"] > 0, co / ref["gross"], 0), atol=1e-12, rtol=0)
    np.testing.assert_allclose(d.objective, ref["objective"], rtol=1e-14)
    np.testing.assert_allclose(d.tensions, F * lam, rtol=1e-15)
    np.testing.assert_array_equal(d.bound, ref["bound"])
    np.testing.assert_array_equal(d.active, F > 1e-9)
    np.testing.assert_array_equal(d.negative, F < -1e-9)
    assert set(np.unique(d.bound)) >= {0, 1, 2, 3, 4}


def test_warm_up_compiles_every_kernel_entry_point_once(model):
    from allocator import allocate_batch
    from allocator._moment_kernel import _moments
    from allocator.formulations._diagnostics import _diagnostics, _diagnostics_one
    from allocator.formulations._qp_kernel import _newton_all, _newton_single
    from allocator.solvers import warm_up

    assert warm_up() >= 0.0
    entries = (_newton_all, _newton_single, _diagnostics, _diagnostics_one, _moments)
    assert all(len(k.signatures) == 1 for k in entries), [k.signatures for k in entries]
    # Writable, non-contiguous and integer inputs still reach the one compiled signature.
    G, T, _ = _rows(model, 3, N=40)
    w = np.ones(6)  # writable
    newton_kernel(G[:, :, ::-1][:, :, ::-1], T.astype(np.float32), w, np.zeros(6, dtype=int), np.full(6, UPPER),
                  np.full(40, 1e-9), np.full(40, 1e-9))
    allocate_batch(np.asfortranarray(T), gazes=np.ascontiguousarray(np.zeros((40, 2), dtype=np.float32)), model=model)
    assert all(len(k.signatures) == 1 for k in entries), [k.signatures for k in entries]
