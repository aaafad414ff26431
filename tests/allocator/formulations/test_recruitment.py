"""recruitment: the criteria against independent solves (scipy SLSQP / HiGHS, cvxpy with SCS-free
solvers, qpsolvers), p = 2 against nonnegative_qp, unattainable torques, degenerate cases, options."""

import numpy as np
import pytest
from scipy.optimize import linprog, lsq_linear, minimize

from allocator import OptionError, allocate, allocate_batch, strategies
from allocator.formulations import STRATEGIES
from tests.allocator.kkt_reference import stationarity_error

pytestmark = pytest.mark.filterwarnings("ignore:Solution may be inaccurate")


def act_matrix(model, gazes):
    """H (N, 3, 6): torque per unit activation, and c = λ/F_max (1/N)."""
    c = model.lam / model.max_force
    G = model.moment_matrix(gazes)
    return G / c[None, None, :], c


@pytest.fixture(scope="module")
def seeded(model):
    rng = np.random.default_rng(14)
    N = 40
    gz = rng.uniform(-30, 30, size=(N, 2))
    H, c = act_matrix(model, gz)
    a = rng.uniform(0, 1, size=(N, 6)) * (rng.uniform(size=(N, 6)) < 0.75)
    T = np.einsum("Nij,Nj->Ni", H, a)
    return gz, H, c, T


def slsqp_polynomial(H, T, w, l, u, p, x0):
    obj = lambda x: float(np.sum(w * np.maximum(x, 0) ** p))  # noqa: E731
    jac = lambda x: p * w * np.maximum(x, 0) ** (p - 1)  # noqa: E731
    cons = {"type": "eq", "fun": lambda x: H @ x - T, "jac": lambda x: H}
    r = minimize(obj, x0, jac=jac, bounds=list(zip(l, u)), constraints=[cons], method="SLSQP",
                 options={"ftol": 1e-15, "maxiter": 500})
    return r.x


def highs_lp(criterion, H, T, w, l, u):
    """Optimal value by HiGHS, then the tie-break min Σa² on the optimal set by qpsolvers/clarabel."""
    n = w.size
    if criterion == "linear":
        r = linprog(w, A_eq=H, b_eq=T, bounds=list(zip(l, u)), method="highs")
        assert r.status == 0
        value = r.fun
        G_ub, h_ub = w[None, :], np.array([value + 1e-10 * (1 + abs(value))])
    else:
        cc = np.r_[np.zeros(n), 1.0]
        A_ub = np.hstack([np.diag(w), -np.ones((n, 1))])
        r = linprog(cc, A_ub=A_ub, b_ub=np.zeros(n), A_eq=np.hstack([H, np.zeros((3, 1))]), b_eq=T,
                    bounds=list(zip(l, u)) + [(None, None)], method="highs")
        assert r.status == 0
        value = r.fun
        G_ub, h_ub = np.diag(w), np.full(n, value + 1e-10 * (1 + abs(value)))
    from qpsolvers import solve_qp

    # daqp: a dual active-set method, exact on this degenerate set (the optimal face).
    x = solve_qp(np.eye(n), np.zeros(n), G_ub, h_ub, H, T, l, u, solver="daqp", primal_tol=1e-12)
    assert x is not None
    return value, x


# ------------------------------------------------------------------------------------------ registry
def test_registered_with_complete_option_specs():
    assert "recruitment" in STRATEGIES
    d = next(s for s in strategies() if s["name"] == "recruitment")
    names = {o["name"] for o in d["options"]}
    assert {"criterion", "p", "normalise", "weights", "lower", "upper", "axis_weights", "tolerance", "backend"} <= names
    for o in d["options"]:
        assert o["doc"] and o["type"] and "default" in o
        if o["name"] in ("criterion", "normalise", "backend"):
            assert o["choices"] and o["default"] in o["choices"]
    crit = next(o for o in d["options"] if o["name"] == "criterion")
    assert crit["choices"] == ["polynomial", "min_max", "linear"] and crit["default"] == "polynomial"


@pytest.mark.parametrize("opts, field", [
    ({"p": 1.0}, "options.p"), ({"p": 10.5}, "options.p"), ({"p": "3"}, "options.p"),
    ({"criterion": "cubic"}, "options.criterion"), ({"normalise": "mvc"}, "options.normalise"),
    ({"backend": "gurobi"}, "options.backend"), ({"weights": {"XX": 1}}, "options.weights.XX"),
    ({"lower": {"LR": 0.5}, "upper": {"LR": 0.2}}, "options.lower.LR"), ({"weights": 0}, "options.weights"),
])
def test_bad_options_name_the_field(opts, field):
    with pytest.raises(OptionError) as exc:
        allocate([1.0, 0, 0], strategy="recruitment", **opts)
    assert exc.value.field == field


# ------------------------------------------------------------------------------------------ p = 2
@pytest.mark.parametrize("per_row", [False, True])
def test_p2_equals_nonnegative_qp_with_matching_bounds(model, seeded, per_row):
    gz, H, c, T = seeded
    rng = np.random.default_rng(2)
    T = np.vstack([T, rng.normal(size=(8, 3)) * 40.0])  # some unattainable
    gz = np.vstack([gz, rng.uniform(-30, 30, size=(8, 2))]) if per_row else None
    w = np.array([1.0, 2.0, 0.5, 1.0, 3.0, 1.5])
    lo = np.array([0.0, 0.05, 0.0, 0.1, 0.0, 0.0])
    up = np.array([1.0, 0.9, 1.0, 0.8, 1.0, 1.0])
    r = allocate_batch(T, gazes=gz, strategy="recruitment", p=2, weights=list(w), lower=list(lo), upper=list(up))
    q = allocate_batch(T, gazes=gz, strategy="nonnegative_qp", weights=list(w * c * c), lower=list(lo / c),
                       upper=list(up / c))
    assert (r.status == q.status).all()
    assert (r.status == "unattainable").sum() >= 4
    np.testing.assert_allclose(r.forces, q.forces, atol=1e-7)


# ------------------------------------------------------------------------------------------ polynomial
@pytest.mark.parametrize("p", [1.5, 3.0, 4.0])
@pytest.mark.parametrize("per_row", [False, True])
def test_polynomial_against_slsqp_and_kkt(model, seeded, p, per_row):
    gz, H, c, T = seeded
    if not per_row:
        H = np.broadcast_to(H[0], H.shape)
        T = np.einsum("ij,Nj->Ni", H[0], np.random.default_rng(5).uniform(0, 1, size=(T.shape[0], 6)) * 0.7)
    one = {"horizontal_deg": float(gz[0, 0]), "vertical_deg": float(gz[0, 1])}
    r = allocate_batch(T, gazes=gz if per_row else one, strategy="recruitment", p=p)
    assert (r.status == "optimal").all()
    A = r.extra["activation"]
    np.testing.assert_allclose(A, r.forces * c, atol=1e-12)
    w, l, u = np.ones(6), np.zeros(6), np.ones(6)
    for i in range(0, T.shape[0], 3):
        x = slsqp_polynomial(H[i], T[i], w, l, u, p, np.clip(A[i] + 0.05, 0, 1))
        fx, fa = np.sum(x**p), np.sum(A[i] ** p)
        assert fa <= fx * (1 + 1e-7) + 1e-12  # never worse than an independent solver
        np.testing.assert_allclose(A[i], x, atol=2e-4)
        # Independent KKT (HiGHS LP over the multipliers): gradient p aᵖ⁻¹ = (p aᵖ⁻²) ⊙ a.
        wk = p * np.where(A[i] > 0, np.maximum(A[i], 1e-300) ** (p - 2), 1.0)
        assert stationarity_error(H[i], A[i], wk, l, u) < 1e-7
        assert np.linalg.norm(H[i] @ A[i] - T[i]) <= 1e-8 * (1 + np.linalg.norm(T[i]))


def test_batched_polynomial_matches_cvxpy_reference(model, seeded):
    gz, H, c, T = seeded
    r = allocate_batch(T[:15], gazes=gz[:15], strategy="recruitment")
    ref = allocate_batch(T[:15], gazes=gz[:15], strategy="recruitment", backend="cvxpy")
    assert (ref.status == "optimal").all() and all(b.startswith("cvxpy") for b in ref.backend)
    np.testing.assert_allclose(r.forces, ref.forces, atol=5e-5)


# ------------------------------------------------------------------------------------------ LPs
@pytest.mark.parametrize("criterion", ["linear", "min_max"])
@pytest.mark.parametrize("weights", [None, [1.0, 1.3, 0.7, 2.0, 1.0, 0.9]])
def test_lp_criteria_against_highs(model, seeded, criterion, weights):
    gz, H, c, T = seeded
    opts = {"criterion": criterion} | ({"weights": weights} if weights else {})
    r = allocate_batch(T, gazes=gz, strategy="recruitment", **opts)
    assert (r.status == "optimal").all()
    A = r.extra["activation"]
    w = np.ones(6) if weights is None else np.array(weights)
    for i in range(T.shape[0]):
        value, x = highs_lp(criterion, H[i], T[i], w, np.zeros(6), np.ones(6))
        mine = A[i] @ w if criterion == "linear" else np.max(w * A[i])
        assert abs(mine - value) <= 1e-9 * (1 + abs(value))
        assert abs(r.extra["criterion_value"][i] - value) <= 1e-9 * (1 + abs(value))
        np.testing.assert_allclose(A[i], x, atol=1e-6)
    assert r.n_reference == 0


@pytest.mark.parametrize("criterion", ["linear", "min_max"])
def test_lp_criteria_shared_gaze_against_highs(model, criterion):
    gaze = {"horizontal_deg": -12.0, "vertical_deg": 8.0}
    H, c = act_matrix(model, [gaze])
    rng = np.random.default_rng(8)
    T = np.einsum("ij,Nj->Ni", H[0], rng.uniform(0, 1, size=(25, 6)) * (rng.uniform(size=(25, 6)) < 0.7))
    r = allocate_batch(T, gazes=gaze, strategy="recruitment", criterion=criterion)
    assert (r.status == "optimal").all()
    for i in range(25):
        value, x = highs_lp(criterion, H[0], T[i], np.ones(6), np.zeros(6), np.ones(6))
        np.testing.assert_allclose(r.extra["activation"][i], x, atol=1e-6)


def test_lp_batched_matches_cvxpy_reference(model, seeded):
    gz, H, c, T = seeded
    for criterion in ("linear", "min_max"):
        r = allocate_batch(T[:10], gazes=gz[:10], strategy="recruitment", criterion=criterion)
        ref = allocate_batch(T[:10], gazes=gz[:10], strategy="recruitment", criterion=criterion, backend="cvxpy")
        np.testing.assert_allclose(r.forces, ref.forces, atol=1e-6)


# ------------------------------------------------------------------------------------------ unattainable
@pytest.mark.parametrize("criterion", ["polynomial", "linear", "min_max"])
def test_unattainable_least_residual_first(model, criterion):
    rng = np.random.default_rng(21)
    gz = rng.uniform(-25, 25, size=(12, 2))
    H, c = act_matrix(model, gz)
    T = rng.normal(size=(12, 3)) * 60.0
    r = allocate_batch(T, gazes=gz, strategy="recruitment", criterion=criterion)
    out = np.flatnonzero(r.status == "unattainable")
    assert out.size >= 9
    for i in out:
        best = lsq_linear(H[i], T[i], bounds=(np.zeros(6), np.ones(6)), method="bvls", tol=1e-15)
        assert r.residual_norm[i] <= np.linalg.norm(H[i] @ best.x - T[i]) * (1 + 1e-7) + 1e-9
        assert r.residual_norm[i] > 1e-3
    # With a unique least-residual force vector every criterion gives it.
    q = allocate_batch(T, gazes=gz, strategy="recruitment", criterion="polynomial")
    np.testing.assert_allclose(r.forces[out], q.forces[out], atol=1e-7)


# ------------------------------------------------------------------------------------------ degenerate
@pytest.mark.parametrize("criterion", ["polynomial", "linear", "min_max"])
def test_zero_torque_gives_zero_activation(model, criterion):
    r = allocate_batch(np.zeros((3, 3)), gazes=[{"horizontal_deg": h, "vertical_deg": 0} for h in (-20, 0, 20)],
                       strategy="recruitment", criterion=criterion)
    assert (r.status == "optimal").all()
    assert np.abs(r.forces).max() <= 1e-12


@pytest.mark.parametrize("criterion", ["polynomial", "linear", "min_max"])
def test_torque_on_the_attainable_boundary(model, criterion):
    """T = H a with a at a vertex of the box (every muscle at 0 or 1): a point of the attainable set's
    boundary whose only preimage is that vertex, so every criterion must return it."""
    rng = np.random.default_rng(3)
    gz = rng.uniform(-20, 20, size=(6, 2))
    H, c = act_matrix(model, gz)
    out = []
    for i in range(6):
        # The vertex of the attainable zonotope in a random direction d: aᵢ = 1 where hᵢ·d > 0.
        d = rng.normal(size=3)
        out.append(((H[i].T @ d) > 0).astype(float))
    a = np.array(out)
    T = np.einsum("Nij,Nj->Ni", H, a)
    r = allocate_batch(T, gazes=gz, strategy="recruitment", criterion=criterion)
    assert set(r.status) <= {"optimal", "unattainable"}
    assert (r.residual_norm <= 1e-7 * (1 + np.linalg.norm(T, axis=1))).all()
    np.testing.assert_allclose(r.extra["activation"], a, atol=1e-5)


@pytest.mark.parametrize("criterion", ["polynomial", "linear", "min_max"])
def test_pinned_bounds(model, seeded, criterion):
    gz, H, c, T = seeded
    lo, up = {"SO": 0.3, "IR": 0.0}, {"SO": 0.3, "IR": 0.0}
    r = allocate_batch(T[:8] * 0.5, gazes=gz[:8], strategy="recruitment", criterion=criterion, lower=lo, upper=up)
    A = r.extra["activation"]
    so, ir = model.index("SO"), model.index("IR")
    assert np.all(A[:, so] == 0.3) and np.all(A[:, ir] == 0.0)
    l, u = np.zeros(6), np.ones(6)
    l[so] = u[so] = 0.3
    u[ir] = 0.0
    for i in np.flatnonzero(r.status == "optimal"):
        if criterion == "polynomial":
            x = slsqp_polynomial(H[i], T[i] * 0.5, np.ones(6), l, u, 3.0, np.clip(A[i] + 0.01, l, u))
            assert np.sum(A[i] ** 3) <= np.sum(x**3) * (1 + 1e-7) + 1e-12
            np.testing.assert_allclose(A[i], x, atol=2e-4)
        else:
            value, x = highs_lp(criterion, H[i], T[i] * 0.5, np.ones(6), l, u)
            mine = A[i].sum() if criterion == "linear" else A[i].max()
            assert abs(mine - value) <= 1e-8 * (1 + abs(value))
            np.testing.assert_allclose(A[i], x, atol=1e-5)


def test_min_max_tie_break_when_a_pinned_muscle_sets_the_maximum(model):
    """SO pinned at 0.9: the maximum is 0.9 whatever the others do, so the min–max solutions form a
    set, and the answer must be the least Σa² among them (an independent QP on that set)."""
    gaze = {"horizontal_deg": 10.0, "vertical_deg": 5.0}
    H, c = act_matrix(model, [gaze])
    T = np.array([2.0, -1.0, 3.0])
    r = allocate(T, gaze=gaze, strategy="recruitment", criterion="min_max", lower={"SO": 0.9}, upper={"SO": 0.9})
    assert r.status == "optimal"
    a = np.asarray(r.forces) * c
    l, u = np.zeros(6), np.ones(6)
    so = model.index("SO")
    l[so] = u[so] = 0.9
    value, x = highs_lp("min_max", H[0], T, np.ones(6), l, u)
    assert value == pytest.approx(0.9)
    np.testing.assert_allclose(a, x, atol=1e-6)


# ------------------------------------------------------------------------------------------ API
def test_batch_equals_single_and_normalise_none(model, seeded):
    gz, H, c, T = seeded
    for criterion in ("polynomial", "min_max"):
        b = allocate_batch(T[:4], gazes=gz[:4], strategy="recruitment", criterion=criterion)
        for i in range(4):
            s = allocate(T[i], gaze={"horizontal_deg": gz[i, 0], "vertical_deg": gz[i, 1]}, strategy="recruitment",
                         criterion=criterion)
            np.testing.assert_allclose(np.asarray(s.forces), b.forces[i], atol=1e-9)
    # normalise=none: a = F in N with F ≤ F_max/λ by default; for the bundled model (all F_max/λ
    # close to the LR's 1.471 N) the polynomial solution is then a rescaling of the activation one.
    n = allocate_batch(T[:6], gazes=gz[:6], strategy="recruitment", normalise="none")
    assert (n.status == "optimal").all()
    np.testing.assert_allclose(n.extra["activation"], n.forces, atol=0)
    np.testing.assert_allclose(n.upper, model.max_force / model.lam)


# ------------------------------------------------------------------------------------------ more solvers
def test_polynomial_against_cvxpy_scs(model, seeded):
    cp = pytest.importorskip("cvxpy")
    if "SCS" not in cp.installed_solvers():
        pytest.skip("SCS not installed")
    gz, H, c, T = seeded
    r = allocate_batch(T[:10], gazes=gz[:10], strategy="recruitment", weights=[1, 2, 1, 1, 0.5, 1], lower={"MR": 0.02})
    A = r.extra["activation"]
    w = np.array([1, 2, 1, 1, 0.5, 1.0])
    l = np.zeros(6)
    l[model.index("MR")] = 0.02
    for i in range(10):
        x = cp.Variable(6)
        prob = cp.Problem(cp.Minimize(cp.sum(cp.multiply(w, cp.power(x, 3)))), [H[i] @ x == T[i], x >= l, x <= 1])
        prob.solve(solver=cp.SCS, eps_abs=1e-10, eps_rel=1e-10, max_iters=200000)
        assert prob.status in ("optimal", "optimal_inaccurate")
        np.testing.assert_allclose(A[i], x.value, atol=1e-4)
        assert np.sum(w * A[i] ** 3) <= prob.value * (1 + 1e-6) + 1e-9


def test_rows_the_batched_path_leaves_open_go_to_the_reference_and_are_counted(model, seeded, monkeypatch):
    import allocator.formulations.recruitment as rec

    gz, H, c, T = seeded
    exact = allocate_batch(T[:6], gazes=gz[:6], strategy="recruitment")
    assert exact.n_reference == 0
    real = rec.polynomial_rows
    monkeypatch.setattr(rec, "polynomial_rows", lambda *a, **k: real(*a, **{**k, "max_iter": 0}))
    r = allocate_batch(T[:6], gazes=gz[:6], strategy="recruitment")
    # First the per-row primal polish from Newton's iterate, then the cvxpy reference; both counted.
    assert r.n_reference == 6
    assert set(r.backend) <= {"exact:polynomial+primal_newton", "reference:cvxpy"}
    assert "exact:polynomial+primal_newton" in set(r.backend)
    assert (r.status == "optimal").all() and np.all(r.certificate <= 1e-5)
    np.testing.assert_allclose(r.forces, exact.forces, atol=5e-5)
    monkeypatch.setattr(rec, "primal_polish", lambda *a, **k: None)
    r = allocate_batch(T[:6], gazes=gz[:6], strategy="recruitment")
    assert r.n_reference == 6 and all(b == "reference:cvxpy" for b in r.backend)
    assert (r.status == "optimal").all() and np.all(r.certificate <= 1e-5)
    np.testing.assert_allclose(r.forces, exact.forces, atol=5e-5)


def test_larger_exponent_is_certified_or_referenced(model, seeded):
    gz, H, c, T = seeded
    r = allocate_batch(T[:20], gazes=gz[:20], strategy="recruitment", p=5)
    assert (r.status == "optimal").all()
    A = r.extra["activation"]
    for i in range(0, 20, 4):
        x = slsqp_polynomial(H[i], T[i], np.ones(6), np.zeros(6), np.ones(6), 5.0, np.clip(A[i] + 0.05, 0, 1))
        assert np.sum(A[i] ** 5) <= np.sum(x**5) * (1 + 1e-6) + 1e-12


# ------------------------------------------------------------------------------------------ CLI
def test_cli_allocate_and_compare_take_the_strategy_spec(tmp_path, capsys):
    import json

    from allocator.cli import main

    assert main(["allocate", "--torque", "0", "0", "1", "--strategy", "recruitment:criterion=min_max", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["strategy"] == "recruitment" and d["options"] == {"criterion": "min_max"} and d["status"] == "optimal"
    assert main(["allocate", "--torque", "0", "0", "1", "--strategy", "recruitment:criterion=cubic"]) == 2
    assert "valid choices: polynomial, min_max, linear" in capsys.readouterr().err
    out = tmp_path / "cmp"
    assert main(["compare", "--suite", "primitives", "--strategies", "recruitment", "recruitment:criterion=linear",
                 "--out", str(out)]) == 0
    summary = (out / "summary.md").read_text()
    assert "`recruitment`" in summary and "`recruitment:criterion=linear`" in summary
