"""Seeded sets of the bounded QP (:class:`allocator.formulations._qp_problem.BoundedQP`) shared by the
tier count (:mod:`benchmarks.qp_tiers`) and the agreement test of every QP implementation
(``tests/allocator/formulations/test_engine_agreement.py``).

Every set mixes what its name says with the default case; units as the engine's (G mm, T N·mm, F N):

* ``attainable``: one G (primary position), T = G F for F uniform in [0, 1.471] N, muscles off w.p. 0.3;
* ``unattainable``: one G, T in random directions at 1.2–3 × the support of the attainable set;
* ``gazes``: one G per row (Fick gazes uniform in ±30°), 70 % attainable, 30 % × 4;
* ``pinned``: one G, lower bounds 0.2 N on two muscles and two muscles pinned (l = u = 0.4 N);
* ``left_eye``: the mirrored (left-eye) model, per-row gazes, mixed as ``gazes``;
* ``muscles12``: per-row G with 12 columns (two six-muscle sets at different gazes), mixed;
* ``parallel``: one G with a seventh column parallel to the first (not in general position), mixed;
* ``planar``: one G whose columns all lie in a plane (rank 2: the attainable set is flat), T in
  that plane (70 % attainable) or off it;
* ``extended``: per-row gazes, per-row bounds (some pinned) and a linear term c ≠ 0, mixed.
"""

from __future__ import annotations

import numpy as np

from allocator import EyeModel
from allocator.formulations._qp_problem import BoundedQP

SEED = 20
UPPER = 1.471
NAMES = ("attainable", "unattainable", "gazes", "pinned", "left_eye", "muscles12", "parallel", "planar", "extended")


def _forces(rng, N, n, lo=0.0, hi=UPPER):
    return rng.uniform(lo, hi, size=(N, n)) * (rng.uniform(size=(N, n)) < 0.7)


def _torques(G, F):
    return F @ G[0].T if G.shape[0] == 1 else np.einsum("Nik,Nk->Ni", G, F)


def _mix(rng, T, frac=0.3, factor=4.0):
    out = T.copy()
    k = rng.uniform(size=T.shape[0]) < frac
    out[k] *= factor
    return out


def seeded_set(name: str, N: int = 2000, seed: int = SEED) -> BoundedQP:
    """The set ``name`` (one of :data:`NAMES`) with N rows."""
    rng = np.random.default_rng([seed, NAMES.index(name)])
    model = EyeModel.default()
    w, a = np.ones(6), np.ones(3)
    l, u = np.zeros(6), np.full(6, UPPER)
    if name == "attainable":
        G = model.moment_matrix()[None]
        return BoundedQP(G, _torques(G, _forces(rng, N, 6)), w, l, u, a)
    if name == "unattainable":
        G = model.moment_matrix()[None]
        d = rng.normal(size=(N, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        h = np.maximum(d @ G[0], 0.0) @ u  # support of {G F : 0 ≤ F ≤ u} in direction d
        return BoundedQP(G, d * (h * rng.uniform(1.2, 3.0, N))[:, None], w, l, u, a)
    if name == "pinned":
        G = model.moment_matrix()[None]
        l = np.array([0.2, 0.0, 0.4, 0.2, 0.0, 0.4])
        u = np.array([UPPER, UPPER, 0.4, UPPER, UPPER, 0.4])
        F = np.clip(_forces(rng, N, 6), l, u)
        return BoundedQP(G, _mix(rng, _torques(G, F)), w, l, u, a)
    gz = rng.uniform(-30, 30, size=(N, 2))
    if name in ("gazes", "left_eye"):
        m = model if name == "gazes" else model.mirrored()
        G = m.moment_matrix(gz)
        return BoundedQP(G, _mix(rng, _torques(G, _forces(rng, N, 6))), w, l, u, a)
    if name == "muscles12":
        G = np.concatenate([model.moment_matrix(gz), 0.7 * model.moment_matrix(gz[::-1] * 0.5)], axis=2)
        w12, l12, u12 = rng.uniform(0.5, 2.0, 12), np.zeros(12), np.full(12, UPPER)
        return BoundedQP(G, _mix(rng, _torques(G, _forces(rng, N, 12))), w12, l12, u12, a)
    if name == "parallel":
        G0 = model.moment_matrix()
        G = np.concatenate([G0, 0.5 * G0[:, :1]], axis=1)[None]
        w7, l7, u7 = np.ones(7), np.zeros(7), np.full(7, UPPER)
        return BoundedQP(G, _mix(rng, _torques(G, _forces(rng, N, 7))), w7, l7, u7, a)
    if name == "planar":
        G0 = model.moment_matrix().copy()
        G0[2] = 0.3 * G0[0] - 0.2 * G0[1]  # every column in one plane
        G = G0[None]
        T = _mix(rng, _torques(G, _forces(rng, N, 6)))
        off = rng.uniform(size=N) < 0.15
        T[off, 2] += 5.0  # off the plane: unattainable
        return BoundedQP(G, T, w, l, u, a)
    if name == "extended":
        G = model.moment_matrix(gz)
        L = rng.uniform(0, 0.3, (N, 6)) * (rng.uniform(size=(N, 6)) < 0.5)
        U = L + rng.uniform(0.2, 1.5, (N, 6))
        U[::5, 1] = L[::5, 1]
        c = rng.normal(size=(N, 6)) * 0.5
        T = _mix(rng, _torques(G, rng.uniform(L, U)))
        return BoundedQP(G, T, w, L, U, a, linear=c)
    raise ValueError(f"unknown set {name!r}; choices: {NAMES}")
