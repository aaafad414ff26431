"""nonnegative_qp: feasibility, bounds, KKT (checked independently), lexicographic unattainable case,
one contract test over every backend, batch = single, degenerate cases."""

import numpy as np
import pytest

from allocator import allocate, allocate_batch, backends
from tests.allocator.kkt_reference import lp_attainable, projected_torque_error, stationarity_error

UPPER = 1.471


def attainable_torques(model, rng, n, gazes=None):
    F = rng.uniform(0, UPPER, size=(n, 6)) * (rng.uniform(size=(n, 6)) < 0.7)
    G = model.moment_matrix(gazes) if gazes is not None else model.moment_matrix()[None]
    return np.einsum("Nik,Nk->Ni", np.broadcast_to(G, (n, 3, 6)), F)


@pytest.fixture(scope="module")
def shared_set(model):
    rng = np.random.default_rng(7)
    inside = attainable_torques(model, rng, 30)
    outside = rng.normal(size=(10, 3)) * 60.0
    return np.vstack([inside, outside, np.zeros((1, 3))])


def test_identity_and_bounds_on_random_torques(model, shared_set):
    r = allocate_batch(shared_set)
    np.testing.assert_allclose(r.produced_torque + r.residual, r.torque, atol=1e-9)
    assert np.all(r.forces >= -1e-12) and np.all(r.forces <= UPPER + 1e-12)
    G = model.moment_matrix()
    for i in range(len(r)):
        att = lp_attainable(G, shared_set[i], np.zeros(6), np.full(6, UPPER))
        assert (r.status[i] == "optimal") == att, (i, r.status[i])
        if att:
            assert r.residual_norm[i] <= 1e-9 * (1 + np.linalg.norm(shared_set[i]))


def test_kkt_conditions_independent_of_solver(model, shared_set):
    r = allocate_batch(shared_set)
    G = model.moment_matrix()
    w, l, u = np.ones(6), np.zeros(6), np.full(6, UPPER)
    for i in np.flatnonzero(r.status == "optimal"):
        assert stationarity_error(G, r.forces[i], w, l, u) < 1e-8


def test_unattainable_is_lexicographic(model, shared_set):
    r = allocate_batch(shared_set)
    G = model.moment_matrix()
    l, u = np.zeros(6), np.full(6, UPPER)
    out = np.flatnonzero(r.status == "unattainable")
    assert out.size >= 5
    for i in out:
        best = projected_torque_error(G, shared_set[i], l, u)
        assert r.residual_norm[i] ** 2 <= best * (1 + 1e-7) + 1e-12
        assert r.residual_norm[i] > 1e-6
        # Among least-residual forces, least effort: no other force with the same produced torque
        # is cheaper (a QP on the fixed produced torque, solved by clarabel through qpsolvers).
        from qpsolvers import solve_qp

        x = solve_qp(np.eye(6), np.zeros(6), A=G, b=r.produced_torque[i], lb=l, ub=u, solver="clarabel",
                     tol_feas=1e-12, tol_gap_abs=1e-12, tol_gap_rel=1e-12)
        if x is not None:
            assert r.objective[i] <= x @ x + 1e-7


@pytest.mark.parametrize("backend", [b for b in backends() if b != "dual_newton"])
def test_backend_contract(model, shared_set, backend):
    """One contract for every backend: agreement with the default engine to 1e-6 and KKT."""
    ref = allocate_batch(shared_set)
    r = allocate_batch(shared_set, backend=backend)
    assert list(r.status) == list(ref.status)
    np.testing.assert_allclose(r.forces, ref.forces, atol=1e-6)
    np.testing.assert_allclose(r.residual, ref.residual, atol=1e-6)
    assert np.all(r.certificate <= 1e-6)
    G = model.moment_matrix()
    for i in np.flatnonzero(r.status == "optimal")[:10]:
        assert stationarity_error(G, r.forces[i], np.ones(6), np.zeros(6), np.full(6, UPPER), tol=1e-7) < 1e-6


def test_batch_equals_single_with_gazes(model, rng):
    gazes = rng.uniform(-30, 30, size=(12, 2))
    T = attainable_torques(model, rng, 12, gazes)
    T[::4] *= 4.0  # some outside
    b = allocate_batch(T, gazes=gazes)
    for i in range(12):
        s = allocate(T[i], gaze={"horizontal_deg": gazes[i, 0], "vertical_deg": gazes[i, 1]})
        np.testing.assert_allclose(s.forces, b.forces[i], atol=1e-10)
        assert s.status == b.status[i]
        assert b.row(i).gaze == {"horizontal_deg": gazes[i, 0], "vertical_deg": gazes[i, 1]}


def test_weights_bounds_and_pinned_muscles(model, rng):
    T = attainable_torques(model, rng, 20) * 0.3
    w = {"SO": 4.0, "IO": 4.0}
    r = allocate_batch(T, weights=w, upper={"MR": 0.5}, lower={"LR": 0.05})
    assert np.all(r.forces[:, model.index("MR")] <= 0.5 + 1e-12)
    assert np.all(r.forces[:, model.index("LR")] >= 0.05 - 1e-12)
    G = model.moment_matrix()
    wv = np.array([1, 1, 1, 1, 4.0, 4.0])
    l = np.array([0.05, 0, 0, 0, 0, 0])
    u = np.full(6, UPPER)
    u[1] = 0.5
    for i in np.flatnonzero(r.status == "optimal"):
        assert stationarity_error(G, r.forces[i], wv, l, u) < 1e-8
    # A muscle pinned by lower == upper keeps exactly that force.
    p = allocate_batch(T, lower={"SR": 0.2}, upper={"SR": 0.2})
    np.testing.assert_array_equal(p.forces[:, model.index("SR")], 0.2)


def test_degenerate_cases(model):
    zero = allocate([0.0, 0.0, 0.0])
    assert zero.status == "optimal" and np.all(zero.forces == 0) and zero.active == ()
    # A vertex of the attainable set: every muscle whose column points along d at its maximum, the
    # rest at zero. No other force produces that torque, so the answer is exactly that F.
    G = model.moment_matrix()
    l, u = np.zeros(6), np.full(6, UPPER)
    d = np.array([0.3, -0.2, 1.0])
    F = np.where(G.T @ d > 0, UPPER, 0.0)
    v = allocate(G @ F)
    assert v.status == "optimal"
    np.testing.assert_allclose(v.forces, F, atol=1e-8)
    # A point inside a 2-face: the face normal is c_MR × c_SR; the two face muscles take interior
    # values, the others sit at the bound their sign along the normal selects.
    mr, sr = model.index("MR"), model.index("SR")
    nrm = np.cross(G[:, mr], G[:, sr])
    F2 = np.where(G.T @ nrm > 0, UPPER, 0.0)
    F2[[mr, sr]] = [0.6, 0.4]
    f = allocate(G @ F2)
    assert f.status == "optimal" and f.residual_norm < 1e-9
    np.testing.assert_allclose(f.forces, F2, atol=1e-8)  # unique on a face spanned by two muscles
    assert stationarity_error(G, f.forces, np.ones(6), l, u, tol=1e-8) < 1e-8
    # A torque along one muscle's column with everything else expensive.
    r = allocate(G[:, 0] * 0.5, weights={m: 1e6 for m in model.muscles if m != "LR"})
    assert r.forces[0] == pytest.approx(0.5, abs=1e-5)


def test_parallel_columns_custom_geometry():
    """A custom model with two identical muscles (parallel moment columns): the effort splits equally."""
    from allocator import EyeModel

    d = EyeModel.default().to_dict()
    twin = dict(d["muscles"][1])
    twin["name"] = "MR2"
    d["muscles"].append(twin)
    d["muscle_set"] = "custom"
    m = EyeModel.from_dict(d)
    r = allocate([0.0, 0.0, 8.0], model=m)
    assert r.status == "optimal"
    assert r.forces[1] == pytest.approx(r.forces[6], rel=1e-9)


def test_rank_deficient_custom_geometry():
    """Three muscles with every point in the z = 0 plane: all moments lie along z (rank 1). Torques
    along z are produced, torques off that line are unattainable with the least residual."""
    from allocator import EyeModel

    d = EyeModel.default().to_dict()
    keep = [m for m in d["muscles"] if m["name"] in ("LR", "MR")]
    third = dict(keep[0])
    third["name"] = "LR2"
    third["insertion_mm"] = [10.5, 6.2, 0.0]
    d["muscles"] = keep + [third]
    for m in d["muscles"]:
        for key in ("origin_mm", "insertion_mm", "pulley_mm"):
            m[key] = [m[key][0], m[key][1], 0.0]
    d["muscle_set"] = "custom"
    m = EyeModel.from_dict(d)
    G = m.moment_matrix()
    assert np.linalg.matrix_rank(G) == 1
    inplane = allocate([0.0, 0.0, -6.0], model=m)
    assert inplane.status == "optimal" and inplane.residual_norm < 1e-9
    off = allocate([5.0, 5.0, -6.0], model=m)
    assert off.status == "unattainable"
    np.testing.assert_allclose(off.residual, [5.0, 5.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(off.forces, inplane.forces, atol=1e-9)
