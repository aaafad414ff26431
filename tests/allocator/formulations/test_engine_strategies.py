"""Fast paths of pseudo_inverse and min_activation equal their direct definitions (no timing).

pseudo_inverse: the closed-form pseudo-inverse of many (3, n) matrices and the per-pattern grouping
of switched-off muscles equal ``np.linalg.pinv`` row by row. min_activation: the closed-form small
supports equal least squares, and the batched search equals a brute force over supports whose
every candidate is solved by the per-row reference.
"""

from itertools import combinations

import numpy as np
import pytest

from allocator import allocate, allocate_batch
from allocator.formulations._base import torque_scale
from tests.allocator.kkt_reference import reference_solution as lexicographic_row
from allocator.formulations.min_activation import _small_support
from allocator.formulations.pseudo_inverse import _augmented_solve, _pinv_rows

UPPER = 1.471


def test_pinv_rows_equals_numpy_including_degenerate_rows():
    rng = np.random.default_rng(31)
    X = rng.normal(size=(200, 3, 6))
    X[5, 2] = X[5, 0]  # rank 2
    X[9] = 0.0  # rank 0
    X[17, :, 3:] = 0.0
    X[17, 2] = 1e-9 * X[17, 1]  # nearly rank 2: ill-conditioned, must go to the SVD
    np.testing.assert_allclose(_pinv_rows(X), np.linalg.pinv(X), atol=1e-12, rtol=0)


def test_per_request_gazes_equal_pinv_per_row(model):
    rng = np.random.default_rng(32)
    gz = rng.uniform(-40, 40, size=(150, 2))
    T = rng.normal(size=(150, 3)) * 5
    r = allocate_batch(T, strategy="pseudo_inverse", gazes=gz)
    Gs = model.moment_matrix(gz)
    expect = np.einsum("Nki,Ni->Nk", np.linalg.pinv(Gs), T)
    np.testing.assert_allclose(r.forces, expect, atol=1e-12, rtol=0)
    s = allocate(T[7], strategy="pseudo_inverse", gaze={"horizontal_deg": gz[7, 0], "vertical_deg": gz[7, 1]})
    np.testing.assert_allclose(s.forces, r.forces[7], atol=1e-12)


@pytest.mark.parametrize("shared", [True, False])
def test_switched_off_patterns_equal_row_by_row(model, shared):
    """Rows with the same switched-off pattern share one pseudo-inverse; the result equals computing
    every row on its own."""
    rng = np.random.default_rng(33)
    N, n = 120, 6
    off = rng.uniform(size=(N, n)) < 0.3
    off[:40] = off[0]  # many rows share a pattern
    T = rng.normal(size=(N, 3)) * 5
    A = np.array([[1.0, -1.0, 0, 0, 0, 0]])
    alpha = np.array([0.1])
    eps = rng.uniform(size=n)
    G = model.moment_matrix()[None] if shared else model.moment_matrix(rng.uniform(-30, 30, size=(N, 2)))
    F = _augmented_solve(G, T, A, alpha, eps, off)
    for i in range(N):
        Gi = G[0] if shared else G[i]
        one = _augmented_solve(Gi[None], T[i:i + 1], A, alpha, eps, off[i:i + 1])
        np.testing.assert_allclose(F[i], one[0], atol=1e-12, rtol=0)
        np.testing.assert_array_equal(F[i][off[i]], 0.0)


def test_redistribute_batch_equals_single(model):
    rng = np.random.default_rng(34)
    T = rng.normal(size=(80, 3)) * 8
    b = allocate_batch(T, strategy="pseudo_inverse", redistribute=True)
    for i in range(0, 80, 9):
        s = allocate(T[i], strategy="pseudo_inverse", redistribute=True)
        np.testing.assert_allclose(s.forces, b.forces[i], atol=1e-12)
        assert s.status == b.status[i]


@pytest.mark.parametrize("k", [1, 2, 3])
def test_small_support_equals_least_squares(k):
    rng = np.random.default_rng(35 + k)
    Gs = rng.normal(size=(50, 3, k))
    rhs = rng.normal(size=(50, 3))
    Gs[3, :, -1] = Gs[3, :, 0] * 2.0 if k > 1 else 0.0  # dependent columns → not unique
    x, unique = _small_support(Gs, rhs)
    for i in range(50):
        if not unique[i]:
            assert i == 3
            continue
        ref, *_ = np.linalg.lstsq(Gs[i], rhs[i], rcond=None)
        np.testing.assert_allclose(x[i], ref, atol=1e-10)
    assert not unique[3]


def brute_force_min_activation(G, T, l, u, tol=1e-9):
    """Fewest muscles, then least effort, every candidate support solved by the per-row reference."""
    n = G.shape[1]
    w, a = np.ones(n), np.ones(3)
    tol_abs = tol * float(torque_scale(T[None])[0])
    x_full, att_full, _ = lexicographic_row(G, T, w, l, u, a, tol_abs)
    target = T if att_full else G @ x_full
    for k in range(n + 1):
        best = None
        for S in combinations(range(n), k):
            ur = l.copy()
            ur[list(S)] = u[list(S)]
            x, att, _ = lexicographic_row(G, target, w, l, ur, a, tol_abs)
            if att and (best is None or x @ x < best @ best - 1e-12):
                best = x
        if best is not None:
            return best, k, att_full
    raise AssertionError("no support")


def test_min_activation_per_request_gazes_equals_brute_force(model):
    rng = np.random.default_rng(36)
    gz = rng.uniform(-30, 30, size=(8, 2))
    Gs = model.moment_matrix(gz)
    F = rng.uniform(0, UPPER, size=(8, 6)) * (rng.uniform(size=(8, 6)) < 0.6)
    T = np.einsum("Nik,Nk->Ni", Gs, F)
    T[6] = rng.normal(size=3) * 60  # unattainable: least residual first
    r = allocate_batch(T, strategy="min_activation", gazes=gz)
    l, u = np.zeros(6), np.full(6, UPPER)
    for i in range(8):
        x, k, att = brute_force_min_activation(Gs[i], T[i], l, u)
        assert (r.status[i] == "optimal") == att
        assert int(np.sum(r.forces[i] > 1e-9)) == k
        np.testing.assert_allclose(r.forces[i], x, atol=1e-8)
