"""min_activation: the count equals a brute-force LP search, least effort among minimal supports,
all minimal sets, MILP = enumeration, unattainable torques."""

from itertools import combinations

import numpy as np
import pytest
from qpsolvers import solve_qp

from allocator import allocate, allocate_batch
from tests.allocator.kkt_reference import lp_attainable

UPPER = 1.471


def brute_force(G, T, tol=1e-9):
    """Smallest support by LP feasibility over every subset, and its least-effort QP value."""
    n = G.shape[1]
    for k in range(n + 1):
        feasible = []
        for S in combinations(range(n), k):
            S = list(S)
            if k == 0:
                if np.linalg.norm(T) <= tol:
                    feasible.append((S, 0.0))
                continue
            if lp_attainable(G[:, S], T, np.zeros(k), np.full(k, UPPER)):
                x = solve_qp(np.eye(k), np.zeros(k), A=G[:, S], b=T, lb=np.zeros(k), ub=np.full(k, UPPER),
                             solver="clarabel", tol_feas=1e-12, tol_gap_abs=1e-12, tol_gap_rel=1e-12)
                if x is not None:
                    feasible.append((S, float(x @ x)))
        if feasible:
            return k, feasible
    return None, []


@pytest.fixture(scope="module")
def torques(model):
    rng = np.random.default_rng(11)
    G = model.moment_matrix()
    F = rng.uniform(0, UPPER, size=(12, 6))
    return np.vstack([F @ G.T, [[0.0, 0.0, 0.0]], G[:, 1] * 0.7])


def test_count_and_effort_equal_brute_force(model, torques):
    G = model.moment_matrix()
    r = allocate_batch(torques, strategy="min_activation", all_sets=True)
    for i in range(len(r)):
        k, feasible = brute_force(G, torques[i])
        row = r.row(i)
        assert row.status == "optimal"
        assert len(row.active) == k, (i, row.active, feasible)
        best = min(e for _, e in feasible)
        assert row.objective == pytest.approx(best, rel=1e-6, abs=1e-9)
        names = {tuple(sorted(model.muscles[j] for j in S)) for S, _ in feasible}
        assert {tuple(sorted(s)) for s in row.minimal_sets} == names
        np.testing.assert_allclose(row.residual, 0, atol=1e-9)
        assert np.all(row.forces >= -1e-12) and np.all(row.forces <= UPPER + 1e-12)


def test_zero_torque_and_single_muscle(model, torques):
    z = allocate([0, 0, 0], strategy="min_activation")
    assert z.active == () and z.status == "optimal"
    one = allocate(torques[-1], strategy="min_activation")
    assert one.active == ("MR",)
    assert one.forces_by_muscle["MR"] == pytest.approx(0.7, abs=1e-9)


def test_milp_equals_enumeration(torques):
    a = allocate_batch(torques[:6], strategy="min_activation", method="enumerate", all_sets=True)
    b = allocate_batch(torques[:6], strategy="min_activation", method="milp", all_sets=True)
    np.testing.assert_allclose(a.forces, b.forces, atol=1e-7)
    for i in range(6):
        assert sorted(a.minimal_sets[i]) == sorted(b.minimal_sets[i])


def test_unattainable_least_residual_then_fewest(model):
    T = np.array([0.0, 0.0, 80.0])
    qp = allocate(T)
    r = allocate(T, strategy="min_activation", all_sets=True)
    assert qp.status == r.status == "unattainable"
    assert r.residual_norm == pytest.approx(qp.residual_norm, rel=1e-9)
    G = model.moment_matrix()
    k, _ = brute_force(G, qp.produced_torque, tol=1e-8)
    assert len(r.active) == k


def test_lower_bound_forces_muscle_into_every_set(model, torques):
    r = allocate(torques[0], strategy="min_activation", lower={"LR": 0.01}, all_sets=True)
    assert "LR" in r.active
    assert all("LR" in s for s in r.minimal_sets)
