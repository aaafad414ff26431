"""No wrong answer is called optimal at any torque magnitude (issue 21).

Every criterion here is homogeneous — T, l, u → sT, sl, su scales the answer by s — so a torque of
1e-9 N·mm must get its direction's answer, scaled, and a direction that no admissible force produces
is unattainable at every magnitude. The independent reference solves the exactly rescaled problem
(T/s, u/s with s = ‖T‖) by BVLS (phase 1), HiGHS (the LPs' values) and Clarabel through cvxpy.
Before the fix, recruitment answered torques below 1e-3 N·mm with all-zero or 10⁴× forces marked
optimal, and nonnegative_qp/min_activation called F = 0 optimal for 1e-9 N·mm in an unattainable
direction."""

import warnings

import numpy as np
import pytest
from scipy.optimize import linprog, lsq_linear

from allocator import EyeModel, allocate, allocate_batch
from allocator.model import default_upper

pytestmark = pytest.mark.filterwarnings("ignore:Solution may be inaccurate")
_CLARABEL = {"tol_feas": 1e-10, "tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "warm_start": False}


def _rows(n_rows, seed, lo=-9.0, hi=3.0):
    rng = np.random.default_rng(seed)
    gz = rng.uniform(-40, 40, size=(n_rows, 2))
    d = rng.normal(size=(n_rows, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    mag = 10 ** rng.uniform(lo, hi, size=n_rows)
    return gz, d * mag[:, None]


def _reference(H, T, u, criterion, p=3.0):
    """(x, attainable) of min φ(x) s.t. H x = τ*, 0 ≤ x ≤ u, τ* the least-residual torque; solved in
    units of s = ‖T‖ (exact by homogeneity). φ: "effort" Σx², "polynomial" Σxᵖ, "linear" Σx,
    "min_max" max x (the last two with the tie-break min Σx²)."""
    import cvxpy as cp

    s = float(np.linalg.norm(T))
    t, ub, n = T / s, u / s, H.shape[1]
    x1 = lsq_linear(H, t, bounds=(np.zeros(n), ub), method="bvls", tol=1e-15).x
    att = bool(np.linalg.norm(H @ x1 - t) <= 1e-7)
    tau = t if att else H @ x1
    x = cp.Variable(n)
    # An upper bound far beyond every force is dropped (then checked): Clarabel fails on a box of 1e9.
    cons = [H @ x == tau, x >= 0] + ([x <= ub] if np.max(ub) < 1e4 else [])
    if criterion in ("effort", "polynomial"):
        obj = cp.sum_squares(x) if criterion == "effort" else cp.sum(cp.power(x, p))
        cp.Problem(cp.Minimize(obj), cons).solve(solver=cp.CLARABEL, **_CLARABEL)
    else:
        if criterion == "linear":
            v = linprog(np.ones(n), A_eq=H, b_eq=tau, bounds=[(0, b) for b in ub], method="highs").fun
            extra = [cp.sum(x) <= v * (1 + 1e-9)]
        else:
            r = linprog(np.r_[np.zeros(n), 1.0], A_ub=np.hstack([np.eye(n), -np.ones((n, 1))]), b_ub=np.zeros(n),
                        A_eq=np.hstack([H, np.zeros((3, 1))]), b_eq=tau,
                        bounds=[(0, b) for b in ub] + [(None, None)], method="highs")
            v = r.fun
            extra = [x <= v * (1 + 1e-9)]
        cp.Problem(cp.Minimize(cp.sum_squares(x)), cons + extra).solve(solver=cp.CLARABEL, **_CLARABEL)
    xs = np.asarray(x.value, dtype=float)
    assert np.all(xs <= ub * (1 + 1e-9) + 1e-9)
    return xs * s, att


CASES = [("nonnegative_qp", {}, "effort"), ("recruitment", {}, "polynomial"),
         ("recruitment", {"criterion": "linear"}, "linear"), ("recruitment", {"criterion": "min_max"}, "min_max")]


@pytest.mark.parametrize("strategy, opts, criterion", CASES, ids=[c[2] for c in CASES])
def test_every_magnitude_agrees_with_an_independent_solve(model, strategy, opts, criterion):
    gz, T = _rows(36, seed=21)
    G = model.moment_matrix(gz)
    batch = allocate_batch(T, gazes=gz, strategy=strategy, **opts)
    if strategy == "recruitment":
        c = model.lam / model.max_force
        H, u, got = G / c[None, None, :], np.ones(6), batch.extra["activation"]
    else:
        H, u, got = G, default_upper(model) * np.ones(6), batch.forces
    wrong = []
    for i in range(T.shape[0]):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            x, att = _reference(H[i], T[i], u, criterion)
        want = "optimal" if att else "unattainable"
        scale = np.abs(x).max()
        if criterion == "min_max":  # the tie-break face is ill-conditioned: the value decides, forces loosely
            ok = abs(got[i].max() - x.max()) <= 1e-6 * scale and np.abs(got[i] - x).max() <= 1e-3 * scale
        else:  # Clarabel on the power cone is accurate to about 1e-5 (the failures were 10×–10⁴×)
            ok = np.abs(got[i] - x).max() <= (1e-4 if criterion == "polynomial" else 1e-5) * scale
        if batch.status[i] != want or not ok:
            wrong.append((i, float(np.linalg.norm(T[i])), batch.status[i], want, float(np.abs(got[i] - x).max() / scale)))
    assert not wrong, wrong
    # One call per row gives the same answers (the fast path and the batched path agree).
    for i in range(0, T.shape[0], 6):
        one = allocate(T[i], gaze={"horizontal_deg": gz[i, 0], "vertical_deg": gz[i, 1]}, strategy=strategy, **opts)
        assert one.status == batch.status[i]
        np.testing.assert_allclose(one.forces, batch.forces[i], rtol=1e-6, atol=1e-9 * np.abs(batch.forces[i]).max())


def test_the_issue_row_is_its_direction_scaled(model):
    T = np.array([-7.146e-08, 1.431e-08, -6.847e-08])
    gaze = {"horizontal_deg": -42.28, "vertical_deg": -41.13}
    tiny = allocate(T, gaze=gaze, strategy="recruitment")
    big = allocate(T * 1e6, gaze=gaze, strategy="recruitment")
    assert tiny.status == big.status == "optimal"
    assert np.linalg.norm(tiny.residual) <= 1e-8 * np.linalg.norm(T)
    np.testing.assert_allclose(tiny.forces * 1e6, big.forces, rtol=1e-6, atol=1e-9 * big.forces.max())


@pytest.mark.parametrize("strategy", ["nonnegative_qp", "recruitment", "min_activation"])
def test_attainability_of_a_direction_does_not_depend_on_its_magnitude(strategy):
    m = EyeModel.named("volkmann")
    gaze = {"horizontal_deg": 35.11, "vertical_deg": -34.48}
    rng = np.random.default_rng(3)
    d = rng.normal(size=(60, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    ref = allocate_batch(d * 1e-3, gazes=gaze, strategy=strategy, model=m).status
    assert {"optimal", "unattainable"} <= set(ref)  # both kinds of direction are in the sample
    for k in (1e-9, 1e-6, 1e-1):
        r = allocate_batch(d * k, gazes=gaze, strategy=strategy, model=m)
        np.testing.assert_array_equal(r.status, ref)
        # An unattainable direction keeps its relative residual (9 % in the issue, not "optimal").
        un = ref == "unattainable"
        assert np.all(r.residual_norm[un] > 1e-3 * k)
    for i in np.flatnonzero(ref == "unattainable")[:4]:
        one = allocate(d[i] * 1e-9, gaze=gaze, strategy=strategy, model=m)
        assert one.status == "unattainable"


@pytest.mark.parametrize("strategy, opts", [("nonnegative_qp", {}), ("recruitment", {}), ("min_activation", {}),
                                            ("recruitment", {"criterion": "min_max"})])
def test_zero_torque_is_attained_by_zero_force(model, strategy, opts):
    r = allocate_batch(np.zeros((2, 3)), gazes=[[0, 0], [20, -10]], strategy=strategy, **opts)
    assert (r.status == "optimal").all() and np.all(r.forces == 0)
