"""The bounded QP's typed problem, backend registry and certificate (issue 11 item 2) and the library's
"wrong answers that look right" (issue 13): statuses and forces checked against independent solvers
and solver-independent optimality conditions, at the option limits and at large magnitudes.

Independent yardsticks (none calls the allocator's solvers): LP attainability and the KKT multiplier
LP of ``kkt_reference`` (HiGHS), the least torque error by scipy's trust-region bounded least squares,
and Clarabel called directly through qpsolvers for the least-effort forces.
"""

from __future__ import annotations

import copy
import warnings

import numpy as np
import pytest

from allocator import EyeModel, allocate, allocate_batch, backends
from allocator._certify import THRESHOLDS, certify_rows
from allocator._errors import GazeError, ModelError, TorqueError, UnknownBackendError
from allocator._problem import FLOAT_TORQUE_LIMIT_NMM
from allocator.formulations._qp_backends import ALIASES, KNOWN_BACKENDS, available_backends, get_backend
from allocator.formulations._qp_problem import BoundedQP, QPSolution, Tolerances
from allocator.formulations._qp_solve import solve_problem, statuses
from tests.allocator.kkt_reference import lp_attainable, projected_torque_error, stationarity_error

UPPER = 1.471
MUSCLES = ("LR", "MR", "SR", "IR", "SO", "IO")


def seeded_torques(model, seed, n_in=30, n_out=15, gazes=None):
    rng = np.random.default_rng(seed)
    F = rng.uniform(0, UPPER, size=(n_in, 6)) * (rng.uniform(size=(n_in, 6)) < 0.7)
    G = model.moment_matrix(gazes[:n_in]) if gazes is not None else model.moment_matrix()[None]
    inside = np.einsum("Nik,Nk->Ni", np.broadcast_to(G, (n_in, 3, 6)), F)
    outside = rng.normal(size=(n_out, 3)) * rng.choice([2.0, 30.0, 300.0], size=(n_out, 1))
    return np.vstack([inside, outside])


def clarabel_effort(G, tau, w, l, u):
    from qpsolvers import solve_qp

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return solve_qp(np.diag(w), np.zeros(len(w)), A=G, b=tau, lb=l, ub=u, solver="clarabel",
                        tol_feas=1e-12, tol_gap_abs=1e-12, tol_gap_rel=1e-12)


def check_against_independent(model, T, r, w, l, u, a, gazes=None, force_atol=1e-6):
    """Status = LP attainability; attainable rows: KKT by the multiplier LP; unattainable: the least
    torque error (trust-region LSQ) and least effort on the produced torque (Clarabel)."""
    Gs = model.moment_matrix(gazes) if gazes is not None else np.broadcast_to(model.moment_matrix(), (len(T), 3, 6))
    for i in range(len(T)):
        att = lp_attainable(Gs[i], T[i], l, u)
        assert r.status[i] == ("optimal" if att else "unattainable"), (i, r.status[i], r.backend[i])
        if att:
            assert r.residual_norm[i] <= 1e-9 * (1 + np.linalg.norm(T[i]))
            scale = 1.0 + np.max(w * np.abs(r.forces[i]))
            assert stationarity_error(Gs[i], r.forces[i], w, l, u, tol=1e-7) <= 1e-6 * scale
        else:
            best = projected_torque_error(Gs[i], T[i], l, u, a)
            err = float(np.sum(a * r.residual[i] ** 2))
            assert err <= best * (1 + 1e-6) + 1e-12, (i, err, best)
        x = clarabel_effort(Gs[i], r.produced_torque[i], w, l, u)
        if x is not None:
            np.testing.assert_allclose(r.forces[i], x, atol=force_atol * max(1.0, np.abs(x).max()))


# ------------------------------------------------------------------ typed problem, registry
def test_problem_backend_solution_round_trip(model):
    T = seeded_torques(model, 1)
    G = model.moment_matrix()[None]
    qp = BoundedQP(G, T, np.ones(6), np.zeros(6), np.full(6, UPPER), np.ones(3), Tolerances(1e-9, 1e-9))
    for name in available_backends():
        sol = solve_problem(qp, name)
        assert isinstance(sol, QPSolution) and sol.forces.shape == (len(T), 6)
        assert np.all(sol.solved) and set(statuses(sol)) == {"optimal", "unattainable"}
    # The engine takes one G per row as well as a shared one, and agrees.
    per_row = BoundedQP(np.broadcast_to(G, (len(T), 3, 6)).copy(), T, qp.weights, qp.lower, qp.upper, qp.axis_weights)
    a, b = solve_problem(qp), solve_problem(per_row)
    np.testing.assert_allclose(a.forces, b.forces, atol=1e-10)
    assert list(statuses(a)) == list(statuses(b))


def test_registry_names_alias_and_errors():
    assert available_backends()[0] == "dual_newton" and set(available_backends()) <= set(KNOWN_BACKENDS)
    assert ALIASES == {"active_set": "dual_newton"}
    assert get_backend("active_set") is get_backend("dual_newton")
    T = [[1.0, 0.2, -0.5], [40.0, 0.0, 0.0]]
    old, new = allocate_batch(T, backend="active_set"), allocate_batch(T)
    np.testing.assert_array_equal(old.forces, new.forces)
    assert set(new.backend) == {"dual_newton"}
    with pytest.raises(UnknownBackendError) as e:
        allocate(T[0], backend="gurobi")
    assert e.value.field == "options.backend" and "active_set" in e.value.choices and "dual_newton" in e.value.choices


@pytest.mark.parametrize("backend", available_backends())
def test_contract_every_backend(model, backend):
    """One contract for every registered backend, checked against independent solvers."""
    T = seeded_torques(model, 2, 25, 15)
    r = allocate_batch(T, backend=backend)
    check_against_independent(model, T, r, np.ones(6), np.zeros(6), np.full(6, UPPER), np.ones(3))
    assert np.all(r.certificate <= THRESHOLDS.kkt)


# ------------------------------------------------------------------ certificate
def test_certificate_rejects_wrong_answers_and_accepts_right_ones(model):
    G = model.moment_matrix()
    w, l, u, a = np.ones(6), np.zeros(6), np.full(6, UPPER), np.ones(3)
    T = seeded_torques(model, 3, 10, 10)
    r = allocate_batch(T)
    tol = 1e-9 * (1 + np.linalg.norm(T, axis=1))
    cert, att, ok = certify_rows(G[None], T, r.forces, w, l, u, a, tol, 1e-9)
    assert ok.all() and list(att) == list(r.status == "optimal")
    # Forces that produce the torque but are not of least effort are rejected: F0 strictly inside
    # the box, T = G F0; the least-effort answer differs from F0 (G has a null space).
    F0 = np.random.default_rng(8).uniform(0.3, 1.2, size=(10, 6))
    T0 = F0 @ G.T
    tol0 = 1e-9 * (1 + np.linalg.norm(T0, axis=1))
    _, att2, ok2 = certify_rows(G[None], T0, F0, w, l, u, a, tol0, 1e-9)
    best = allocate_batch(T0)
    assert att2.all() and not ok2.any() and np.all(best.objective < np.sum(F0 * F0, axis=1) - 1e-6)
    # An inaccurate answer to an attainable torque (residual 1e-6 relative, far above the tolerance)
    # is not certified as "unattainable": the separation proof fails.
    att_rows = np.flatnonzero(r.status == "optimal")
    bad = r.forces[att_rows] * (1 - 1e-6)
    _, att3, ok3 = certify_rows(G[None], T[att_rows], bad, w, l, u, a, tol[att_rows], 1e-9)
    assert not att3.any() and not ok3.any()
    # Non-finite forces are never certified.
    nanF = r.forces[:2].copy()
    nanF[0, 0] = np.nan
    c4, _, ok4 = certify_rows(G[None], T[:2], nanF, w, l, u, a, tol[:2], 1e-9)
    assert not ok4[0] and np.isinf(c4[0])


LIMIT_OPTIONS = [
    {"weights": 1e-6},
    {"weights": 1e6},
    {"weights": {m: (1e-6 if k % 2 else 1e6) for k, m in enumerate(MUSCLES)}},
    {"axis_weights": 1e6},
    {"axis_weights": 1e-6},
    {"weights": 1e6, "axis_weights": 1e-6},
    {"weights": 1e-6, "axis_weights": 1e6},
]
#: Axis weights 1e6 and 1e-6 in one vector: the torque error's metric has condition 1e12, and the
#: least-error forces are determined only to about that in double precision. Rows no solver answers
#: to the certificate's gap threshold are ``solver_error`` (honestly), never a wrong "certified" row.
ILL_POSED = [{"axis_weights": [1e6, 1e-6, 1.0]}, {"axis_weights": [1e-6, 1.0, 1e6]}]


def _vectors(opts):
    w = opts.get("weights", 1.0)
    wv = np.array([w[m] for m in MUSCLES]) if isinstance(w, dict) else np.full(6, float(w))
    a = opts.get("axis_weights", 1.0)
    av = np.array(a, dtype=float) if isinstance(a, list) else np.full(3, float(a))
    return wv, av


@pytest.fixture(scope="module")
def limit_set(model):
    gz = np.random.default_rng(4).uniform(-35, 35, size=(40, 2))
    return seeded_torques(model, 5, 25, 15, gazes=gz), gz


@pytest.mark.parametrize("opts", LIMIT_OPTIONS, ids=[str(o) for o in LIMIT_OPTIONS])
def test_option_limits_are_certified_and_agree_with_independent_solvers(model, limit_set, opts):
    """Issue 13: correct answers at the documented limits were labelled solver_error."""
    T, gz = limit_set
    wv, av = _vectors(opts)
    for g in (None, gz):
        r = allocate_batch(T, gazes=g, **opts)
        assert "solver_error" not in set(r.status), r.status_counts()
        check_against_independent(model, T, r, wv, np.zeros(6), np.full(6, UPPER), av, gazes=g, force_atol=1e-5)
    # Every backend agrees with the default at the limits.
    ref = allocate_batch(T, **opts)
    for b in available_backends()[1:]:
        rb = allocate_batch(T, backend=b, **opts)
        assert list(rb.status) == list(ref.status), (b, rb.status_counts())
        np.testing.assert_allclose(rb.forces, ref.forces, atol=1e-5)


@pytest.mark.parametrize("opts", ILL_POSED, ids=[str(o) for o in ILL_POSED])
def test_mixed_extreme_axis_weights_certify_only_right_answers(model, limit_set, opts):
    T, _ = limit_set
    wv, av = _vectors(opts)
    G = model.moment_matrix()
    l, u = np.zeros(6), np.full(6, UPPER)
    for b in available_backends():
        r = allocate_batch(T, backend=b, **opts)
        assert np.mean(r.status == "solver_error") <= 0.05, (b, r.status_counts())
        for i in np.flatnonzero(r.status != "solver_error"):
            assert (r.status[i] == "optimal") == lp_attainable(G, T[i], l, u)
            if r.status[i] == "unattainable":
                best = projected_torque_error(G, T[i], l, u, av)
                assert np.sum(av * r.residual[i] ** 2) <= best * (1 + 1e-5) + 1e-12, (b, i)


# ------------------------------------------------------------------ magnitudes and finiteness
FIELDS = ("forces", "tensions", "produced_torque", "residual", "residual_norm", "objective", "internal_load",
          "co_contraction", "co_contraction_index", "null_space_forces")


def all_finite(r):
    return all(np.all(np.isfinite(np.asarray(getattr(r, f), dtype=float))) for f in FIELDS)


@pytest.mark.parametrize("strategy", ["nonnegative_qp", "min_activation", "pseudo_inverse"])
def test_statuses_right_at_every_admitted_magnitude(model, strategy):
    """Issue 13: torques above ~1e154 N·mm came back optimal with an infinite residual."""
    rng = np.random.default_rng(6)
    D = rng.normal(size=(12, 3))
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    gz = rng.uniform(-30, 30, size=(12, 2))
    for e in (3, 6, 9, 12):
        for g in (None, gz):
            r = allocate_batch(D * 10.0**e, strategy=strategy, gazes=g)
            assert all_finite(r)
            expected = "negative_tension" if strategy == "pseudo_inverse" else "unattainable"
            assert set(r.status) == {expected}
            np.testing.assert_allclose(r.residual_norm, np.linalg.norm(D * 10.0**e - r.produced_torque, axis=1))
            if strategy == "pseudo_inverse":  # unbounded: the torque is produced, with negative forces
                assert np.all(r.residual_norm <= 1e-9 * 10.0**e)
            else:  # bounded: nothing near that torque is attainable (|G F| ≤ ~100 N·mm)
                assert np.all(r.residual_norm >= 10.0**e - 200.0)
    tiny = allocate_batch(D * 1e-300, strategy=strategy)
    assert all_finite(tiny) and set(tiny.status) <= {"optimal", "negative_tension"}
    with pytest.raises(TorqueError) as e:
        allocate_batch([[0.0, 2 * FLOAT_TORQUE_LIMIT_NMM, 0.0]], strategy=strategy)
    assert e.value.field == "torques[0]" and f"{FLOAT_TORQUE_LIMIT_NMM:g}" in str(e.value)


def test_min_activation_never_returns_inactive_forces_as_optimal(model):
    """Issue 13: with tolerance 1e-6 a support whose least-squares forces were slightly negative was
    accepted, then clipped to all zeros and returned as optimal with a residual above the tolerance."""
    rng = np.random.default_rng(7)
    T = rng.normal(size=(60, 3)) * 1e-6
    for tol in (1e-9, 1e-6, 1e-3):
        r = allocate_batch(T, strategy="min_activation", tolerance=tol)
        q = allocate_batch(T, tolerance=tol)
        limit = tol * (1 + np.linalg.norm(T, axis=1))
        opt = r.status == "optimal"
        assert np.all(r.residual_norm[opt] <= limit[opt])
        assert list(r.status) == list(q.status)


def test_pseudo_inverse_epsilon_with_many_rows(model):
    """Issue 13: allocate_batch(strategy="pseudo_inverse", epsilon=…) with several rows raised a numpy
    broadcast error."""
    T = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [0.5, -0.5, 0.2]])
    gz = np.array([[0, 0], [10, 5], [-20, 3], [0, 0]])
    eps = {"LR": 0.1, "SO": 0.2}
    for extra in ({}, {"muscles_off": ["IO"]}):
        for g in (None, gz):
            b = allocate_batch(T, strategy="pseudo_inverse", epsilon=eps, gazes=g, **extra)
            for i in range(len(T)):
                gi = None if g is None else {"horizontal_deg": float(g[i, 0]), "vertical_deg": float(g[i, 1])}
                s = allocate(T[i], strategy="pseudo_inverse", epsilon=eps, gaze=gi, **extra)
                np.testing.assert_allclose(s.forces, b.forces[i], atol=1e-12)
    # ε moves the forces in the null space only: the torque is unchanged.
    b0 = allocate_batch(T, strategy="pseudo_inverse")
    b1 = allocate_batch(T, strategy="pseudo_inverse", epsilon=eps)
    np.testing.assert_allclose(b1.produced_torque, b0.produced_torque, atol=1e-12)
    assert np.abs(b1.forces - b0.forces).max() > 1e-3


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("value", [
    np.array([1 + 1j, 2, 3]), np.array([True, False, True]), [True, 1.0, 2.0], [1 + 2j, 0, 0],
    np.array(["2020-01-01", "2020-01-02", "2020-01-03"], dtype="datetime64[D]"),
])
def test_non_real_torques_are_rejected(value):
    with pytest.raises(TorqueError) as e:
        allocate(value)
    assert e.value.field == "torque" and "real numbers" in str(e.value)
    with pytest.raises(TorqueError):
        allocate_batch([value])


@pytest.mark.parametrize("gazes", [np.array([[1 + 1j, 2.0]]), np.array([[True, False]]),
                                   np.array([["2020-01-01", "2020-01-01"]], dtype="datetime64[D]")])
def test_non_real_gazes_are_rejected(gazes):
    with pytest.raises(GazeError) as e:
        allocate_batch([[1.0, 0, 0]], gazes=gazes)
    assert e.value.field == "gazes"


@pytest.mark.parametrize("lam", [1e-300, 1e308, 1e-30, 1e30])
def test_implausible_lambda_is_a_model_error_naming_the_field(lam):
    d = EyeModel.default().to_dict()
    d["muscles"][0]["lambda"] = lam
    with pytest.raises(ModelError) as e:
        EyeModel.from_dict(d)
    assert e.value.field == "muscles.LR.lambda" and "1000" in str(e.value)


@pytest.mark.parametrize("lam", [1e-3, 1e3])
def test_lambda_at_its_limits_gives_finite_results(lam):
    d = EyeModel.default().to_dict()
    d["muscles"][0]["lambda"] = lam
    d["muscle_set"] = "custom"
    m = EyeModel.from_dict(d)
    T = [[1.0, 0.0, 0.0], [0.0, 5.0, 0.0], [300.0, 0.0, 0.0]]
    for strategy in ("nonnegative_qp", "min_activation", "pseudo_inverse"):
        r = allocate_batch(T, model=m, strategy=strategy)
        assert all_finite(r), strategy
        assert set(r.status) <= {"optimal", "unattainable", "negative_tension", "above_maximum", "solver_error"}


def test_model_sources_null_is_empty_and_bad_sources_are_named():
    d = EyeModel.default().to_dict()
    d["sources"] = None
    assert EyeModel.from_dict(d).sources == {}
    d["sources"] = ["a citation"]
    with pytest.raises(ModelError) as e:
        EyeModel.from_dict(d)
    assert e.value.field == "sources"


def test_backends_listing_is_the_registry():
    assert backends() == available_backends()
