"""Solver-independent optimality checks used by the tests.

The KKT multipliers of ``min ½ Σ wF² s.t. G F = τ, l ≤ F ≤ u`` are searched by a linear program
(HiGHS, via scipy.optimize.linprog) that minimises the stationarity error subject to the sign and
complementarity conditions implied by F. An optimum of ~0 certifies F; nothing here calls the
allocator's solvers.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog


def stationarity_error(G, F, w, l, u, tol=1e-8, free_normal=None):
    """Smallest max-norm of W F − Gᵀν − μ_l + μ_u over ν free, μ ≥ 0 complementary to F's bounds.

    ``free_normal`` (3,) restricts nothing; it is accepted for symmetry with the lexicographic check.
    """
    n = F.size
    at_l = F - l <= tol
    at_u = u - F <= tol
    # variables: ν (3), μ_l (n), μ_u (n), s (1);  minimise s  s.t. |W F − Gᵀν − μ_l + μ_u| ≤ s
    nv = 3 + 2 * n + 1
    c = np.zeros(nv)
    c[-1] = 1.0
    r = w * F
    A = np.hstack([-G.T, -np.eye(n), np.eye(n)])
    A_ub = np.vstack([np.hstack([A, -np.ones((n, 1))]), np.hstack([-A, -np.ones((n, 1))])])
    b_ub = np.concatenate([-r, r])
    bounds = [(None, None)] * 3
    bounds += [(0, None) if at_l[i] else (0, 0) for i in range(n)]
    bounds += [(0, None) if at_u[i] else (0, 0) for i in range(n)]
    bounds += [(0, None)]
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=bounds, method="highs")
    assert res.status == 0, res.message
    return float(res.fun)


def lp_attainable(G, T, l, u):
    """Is T in {G F : l ≤ F ≤ u}? (an LP feasibility problem, HiGHS)."""
    n = G.shape[1]
    res = linprog(np.zeros(n), A_eq=G, b_eq=T, bounds=list(zip(l, u)), method="highs")
    return res.status == 0


def projected_torque_error(G, T, l, u, a=None):
    """Minimal Σ a (G F − T)² over the box, by an independent route: scipy's trust-region
    reflective bounded least squares (not BVLS, which the allocator's reference uses)."""
    from scipy.optimize import lsq_linear

    a = np.ones(3) if a is None else a
    sa = np.sqrt(a)
    res = lsq_linear(sa[:, None] * G, sa * T, bounds=(l, u), method="trf", tol=1e-14, lsmr_tol="auto", max_iter=10000)
    return float(np.sum(a * (G @ res.x - T) ** 2))


def reference_solution(G, T, w, l, u, a, tol_abs):
    """The allocator's per-row reference solver on one row (G (3, n), T (3,)) with absolute torque
    tolerance ``tol_abs`` (N·mm): (F, attainable, how). A yardstick for the batched engine."""
    from allocator.formulations._qp_problem import BoundedQP, Tolerances
    from allocator.formulations._qp_reference import reference_row

    T = np.asarray(T, dtype=float)
    rel = tol_abs / (1.0 + np.linalg.norm(T))
    qp = BoundedQP(np.asarray(G, float)[None], T[None], np.asarray(w, float), np.asarray(l, float),
                   np.asarray(u, float), np.asarray(a, float), Tolerances(torque_rel=rel, force_N=1e-9))
    return reference_row(qp)
