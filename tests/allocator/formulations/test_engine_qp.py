"""The batched exact engine of nonnegative_qp (backend dual_newton, alias active_set) equals the per-row reference.

Reference: ``lexicographic_row`` (BVLS + face fixing + daqp, one row at a time) and, for attainable
torques, daqp called directly. Seeded sets: random feasible torques, torques outside the attainable
set, per-request gazes, axis weights, bounds and weights; degenerate cases: zero torque, torques on
vertices / edges / facets of the attainable set (and just outside them), parallel moment columns,
rank-deficient custom geometry, pinned bounds, more than six muscles. No timing here.
"""

from ctypes import c_int

import numpy as np

from allocator import EyeModel, allocate, allocate_batch
from allocator._problem import build_problem
from allocator.formulations import make_strategy
from tests.allocator.kkt_reference import reference_solution as lexicographic_row
from allocator.formulations._base import torque_scale

UPPER = 1.471
TOL = 1e-9


def reference(G, T, w, l, u, a):
    """Per-row reference solutions (forces, attainable) for G (3, n) or (N, 3, n)."""
    N = T.shape[0]
    tol_abs = TOL * torque_scale(T)
    F, att = [], []
    for i in range(N):
        Gi = G if G.ndim == 2 else G[i]
        x, ok, _ = lexicographic_row(Gi, T[i], w, l, u, a, tol_abs[i])
        F.append(x)
        att.append(ok)
    return np.array(F), np.array(att)


def daqp_rows(G, T, w, l, u):
    import daqp

    n = G.shape[1]
    sense = np.zeros(n + 3, dtype=c_int)
    sense[n:] = 5
    out = []
    for t in T:
        bu = np.concatenate([u, t])
        bl = np.concatenate([l, t])
        x, _, flag, _ = daqp.solve(np.diag(w), np.zeros(n), np.ascontiguousarray(G), bu, bl, sense, primal_tol=1e-12)
        assert flag == 1
        out.append(x)
    return np.array(out)


def feasible(model, rng, n, gazes=None, scale=1.0):
    F = rng.uniform(0, UPPER, size=(n, model.n_muscles)) * (rng.uniform(size=(n, model.n_muscles)) < 0.7)
    G = model.moment_matrix(gazes) if gazes is not None else model.moment_matrix()[None]
    return scale * np.einsum("Nik,Nk->Ni", np.broadcast_to(G, (n, 3, model.n_muscles)), F)


def check_equal(r, F_ref, att_ref, atol=1e-9):
    assert list(r.status) == ["optimal" if a else "unattainable" for a in att_ref]
    np.testing.assert_allclose(r.forces, F_ref, atol=atol, rtol=0)


def test_feasible_equals_daqp_and_reference(model):
    rng = np.random.default_rng(11)
    T = feasible(model, rng, 400)
    r = allocate_batch(T)
    G = model.moment_matrix()
    w, l, u = np.ones(6), np.zeros(6), np.full(6, UPPER)
    np.testing.assert_allclose(r.forces, daqp_rows(G, T, w, l, u), atol=1e-9, rtol=0)
    F_ref, att = reference(G, T[:60], w, l, u, np.ones(3))
    check_equal(allocate_batch(T[:60]), F_ref, att)
    assert r.n_reference == 0 and set(r.backend) == {"dual_newton"}
    assert np.all(r.certificate <= 1e-9)


def test_unattainable_equals_reference(model):
    rng = np.random.default_rng(12)
    T = np.vstack([feasible(model, rng, 40), rng.normal(size=(60, 3)) * 50.0, feasible(model, rng, 20, scale=1.3)])
    G = model.moment_matrix()
    w, l, u, a = np.ones(6), np.zeros(6), np.full(6, UPPER), np.ones(3)
    r = allocate_batch(T)
    F_ref, att = reference(G, T, w, l, u, a)
    assert (~att).sum() >= 60
    check_equal(r, F_ref, att)
    assert r.n_reference == 0  # the default geometry is in general position: no row needs the reference
    assert np.all(r.certificate <= 1e-7)


def test_axis_weights_bounds_and_weights(model):
    rng = np.random.default_rng(13)
    T = np.vstack([feasible(model, rng, 40, scale=0.5), rng.normal(size=(40, 3)) * 30.0])
    opts = dict(axis_weights=[1.0, 4.0, 0.25], weights={"SO": 3.0, "IO": 0.5}, upper={"MR": 0.6}, lower={"LR": 0.05})
    r = allocate_batch(T, **opts)
    w = np.array([1, 1, 1, 1, 3.0, 0.5])
    l = np.array([0.05, 0, 0, 0, 0, 0])
    u = np.full(6, UPPER)
    u[1] = 0.6
    F_ref, att = reference(model.moment_matrix(), T, w, l, u, np.array([1.0, 4.0, 0.25]))
    check_equal(r, F_ref, att)


def test_per_request_gazes_equal_reference(model):
    rng = np.random.default_rng(14)
    gz = rng.uniform(-35, 35, size=(80, 2))
    T = feasible(model, rng, 80, gz)
    T[::3] = rng.normal(size=(T[::3].shape[0], 3)) * 40.0
    r = allocate_batch(T, gazes=gz)
    Gs = model.moment_matrix(gz)
    F_ref, att = reference(Gs, T, np.ones(6), np.zeros(6), np.full(6, UPPER), np.ones(3))
    check_equal(r, F_ref, att)
    assert r.n_reference == 0


def test_chunking_and_threads_do_not_change_results(model, monkeypatch):
    from allocator.formulations import _qp_engine

    rng = np.random.default_rng(15)
    T = np.vstack([feasible(model, rng, 300), rng.normal(size=(60, 3)) * 40.0])
    base = allocate_batch(T)
    monkeypatch.setattr(_qp_engine, "MIN_CHUNK", 16)
    for threads in ("1", "2", "3"):
        monkeypatch.setenv("ALLOCATOR_THREADS", threads)
        r = allocate_batch(T)
        # Equal up to the rounding of differently sized matrix products.
        np.testing.assert_allclose(r.forces, base.forces, atol=1e-13, rtol=0)
        assert list(r.status) == list(base.status)


# ----------------------------------------------------------------------------------- degenerate
def boundary_torques(G, l, u, rng, k):
    """Torques exactly on vertices, edges and facets of the attainable set, with their forces."""
    n = G.shape[1]
    out, forces = [], []
    for _ in range(k):
        d = rng.normal(size=3)
        F = np.where(G.T @ d > 0, u, l)  # vertex: the maximiser of d·G F
        out.append(G @ F)
        forces.append(F)
        i = rng.integers(n)
        e = d - (d @ G[:, i]) / (G[:, i] @ G[:, i]) * G[:, i]  # ⊥ gᵢ: an edge along gᵢ
        F = np.where(G.T @ e > 0, u, l)
        F[i] = rng.uniform(l[i], u[i])
        out.append(G @ F)
        forces.append(F)
        i, j = rng.choice(n, 2, replace=False)
        c = np.cross(G[:, i], G[:, j])  # a facet spanned by gᵢ, gⱼ
        F = np.where(G.T @ c > 0, u, l)
        F[[i, j]] = rng.uniform(l[[i, j]], u[[i, j]])
        out.append(G @ F)
        forces.append(F)
    return np.array(out), np.array(forces)


def test_boundary_of_attainable_set(model):
    rng = np.random.default_rng(16)
    G = model.moment_matrix()
    w, l, u, a = np.ones(6), np.zeros(6), np.full(6, UPPER), np.ones(3)
    Tb, Fb = boundary_torques(G, l, u, rng, 10)
    r = allocate_batch(Tb)
    assert set(r.status) == {"optimal"}
    # On a vertex, edge or facet of a zonotope in general position the forces are unique.
    np.testing.assert_allclose(r.forces, Fb, atol=1e-8)
    # Just outside (along the outward normal) and just inside.
    nrm = np.array([np.cross(G[:, 0], G[:, 1])] * len(Tb))
    out = Tb + 1e-3 * rng.normal(size=Tb.shape)
    for T in (out, Tb * (1 - 1e-7), Tb + 1e-6 * nrm):
        rr = allocate_batch(T)
        F_ref, att = reference(G, T, w, l, u, a)
        check_equal(rr, F_ref, att, atol=1e-7)


def test_zero_torque_and_tiny_torques(model):
    r = allocate_batch(np.zeros((3, 3)))
    assert set(r.status) == {"optimal"} and np.all(r.forces == 0)
    # Far from the upper bounds the solution is positively homogeneous: F(sT) = s F(T). (The per-row
    # reference is only accurate to daqp's primal tolerance at this scale, so it is not the yardstick.)
    rng = np.random.default_rng(22)
    T = feasible(model, rng, 20, scale=0.1)
    big = allocate_batch(T)
    for s in (1e-3, 1e-6, 1e-9):
        small = allocate_batch(s * T)
        assert set(small.status) == {"optimal"}
        np.testing.assert_allclose(small.forces / s, big.forces, atol=1e-9 * np.abs(big.forces).max(), rtol=0)
        assert np.all(small.forces >= 0)


def test_pinned_bounds(model):
    rng = np.random.default_rng(17)
    T = np.vstack([feasible(model, rng, 30, scale=0.4), rng.normal(size=(30, 3)) * 30.0])
    r = allocate_batch(T, lower={"SR": 0.2, "IO": 0.0}, upper={"SR": 0.2, "IO": 0.0})
    l = np.zeros(6)
    u = np.full(6, UPPER)
    l[2] = u[2] = 0.2
    u[5] = 0.0
    F_ref, att = reference(model.moment_matrix(), T, np.ones(6), l, u, np.ones(3))
    check_equal(r, F_ref, att)
    np.testing.assert_array_equal(r.forces[:, 2], 0.2)
    np.testing.assert_array_equal(r.forces[:, 5], 0.0)


def twin_model():
    d = EyeModel.default().to_dict()
    twin = dict(d["muscles"][1])
    twin["name"] = "MR2"
    d["muscles"].append(twin)
    d["muscle_set"] = "custom"
    return EyeModel.from_dict(d)


def test_parallel_columns_are_exact():
    m = twin_model()
    rng = np.random.default_rng(18)
    T = np.vstack([feasible(m, rng, 30), rng.normal(size=(15, 3)) * 40.0])
    r = allocate_batch(T, model=m)
    n = m.n_muscles
    F_ref, att = reference(m.moment_matrix(), T, np.ones(n), np.zeros(n), np.full(n, UPPER), np.ones(3))
    check_equal(r, F_ref, att, atol=1e-8)
    # Identical columns, equal weights: the effort splits equally between the twins.
    np.testing.assert_allclose(r.forces[:, 1], r.forces[:, 6], atol=1e-8)


def test_rank_deficient_geometry_is_exact():
    d = EyeModel.default().to_dict()
    keep = [mm for mm in d["muscles"] if mm["name"] in ("LR", "MR")]
    third = dict(keep[0])
    third["name"] = "LR2"
    third["insertion_mm"] = [10.5, 6.2, 0.0]
    d["muscles"] = keep + [third]
    for mm in d["muscles"]:
        for key in ("origin_mm", "insertion_mm", "pulley_mm"):
            mm[key] = [mm[key][0], mm[key][1], 0.0]
    d["muscle_set"] = "custom"
    m = EyeModel.from_dict(d)
    T = np.array([[0, 0, -6.0], [5.0, 5.0, -6.0], [0, 0, 3.0], [1.0, 0, 0], [0, 0, -100.0]])
    r = allocate_batch(T, model=m)
    F_ref, att = reference(m.moment_matrix(), T, np.ones(3), np.zeros(3), np.full(3, UPPER), np.ones(3))
    check_equal(r, F_ref, att)
    assert r.n_reference >= 1  # a flat attainable set is handed to the reference, and counted
    assert all(b.startswith("reference:") for b, s in zip(r.backend, r.status) if s == "unattainable")


def test_more_than_six_muscles_per_request_gazes():
    m = twin_model()
    rng = np.random.default_rng(19)
    gz = rng.uniform(-25, 25, size=(30, 2))
    T = feasible(m, rng, 30, gz)
    T[::4] *= 3.0
    r = allocate_batch(T, model=m, gazes=gz)
    n = m.n_muscles
    F_ref, att = reference(m.moment_matrix(gz), T, np.ones(n), np.zeros(n), np.full(n, UPPER), np.ones(3))
    check_equal(r, F_ref, att, atol=1e-8)


def test_single_equals_batch_row(model):
    rng = np.random.default_rng(20)
    T = np.vstack([feasible(model, rng, 5), rng.normal(size=(5, 3)) * 40])
    b = allocate_batch(T)
    for i in range(len(T)):
        s = allocate(T[i])
        np.testing.assert_allclose(s.forces, b.forces[i], atol=1e-12)
        assert s.status == b.status[i]


def test_solve_reports_certificates_and_reference_count(model):
    rng = np.random.default_rng(21)
    T = np.vstack([feasible(model, rng, 50), rng.normal(size=(50, 3)) * 40])
    strat = make_strategy("nonnegative_qp", {})
    raw = strat.solve(build_problem(model, T), strat.resolve(model))
    assert raw.n_reference == 0
    assert np.all(np.isfinite(raw.certificate)) and np.all(raw.certificate <= 1e-7)
    assert set(raw.status) == {"optimal", "unattainable"}


def test_many_muscles_without_free_set_tables():
    """Beyond ten muscles the 2ⁿ free-set tables are not built; J is formed per row instead."""
    d = EyeModel.default().to_dict()
    base = list(d["muscles"])
    for k in range(6):
        t = dict(base[k])
        t["name"] = base[k]["name"] + "b"
        t["insertion_mm"] = [x * (1 + 0.03 * (k + 1)) for x in t["insertion_mm"]]
        d["muscles"].append(t)
    d["muscle_set"] = "custom"
    m = EyeModel.from_dict(d)
    n = m.n_muscles
    assert n > 10
    rng = np.random.default_rng(23)
    T = np.vstack([feasible(m, rng, 40, scale=0.5), rng.normal(size=(10, 3)) * 80.0])
    r = allocate_batch(T, model=m)
    F_ref, att = reference(m.moment_matrix(), T, np.ones(n), np.zeros(n), np.full(n, UPPER), np.ones(3))
    check_equal(r, F_ref, att)


def test_facet_projection_with_axis_weights_equals_reference(model):
    """The kernel enumerates every facet of an unattainable row in the axis-weighted metric."""
    rng = np.random.default_rng(24)
    a = np.array([10.0, 0.1, 1.0])
    T = rng.normal(size=(80, 3)) * 30.0
    r = allocate_batch(T, axis_weights=list(a))
    F_ref, att = reference(model.moment_matrix(), T, np.ones(6), np.zeros(6), np.full(6, UPPER), a)
    check_equal(r, F_ref, att)
    assert r.n_reference == 0
