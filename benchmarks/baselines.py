"""Per-call baselines: one solver call (or a lexicographic sequence of calls) per request.

* ``daqp`` through its own API (``daqp.solve``): min ½ FᵀWF s.t. G F = T, l ≤ F ≤ u; when that is
  infeasible, phase 1 min ½ Σ aₖ sₖ² (+ 1e-12 ½ FᵀWF, daqp needs a positive definite Hessian) s.t.
  G F + s = T, l ≤ F ≤ u, then phase 2 with T replaced by the least-residual torque G F;
* ``quadprog``, ``clarabel``, ``osqp`` through qpsolvers and ``cvxpy`` (+ Clarabel, a parametrised
  DPP problem compiled once): the project's own per-row backends
  (:func:`allocator.solvers.solve_row_with`), the same lexicographic sequence.

Each returns forces (N, n) for requests (N, 3) with one G (3, n) or per-request G (N, 3, n).
"""

from __future__ import annotations

from ctypes import c_int

import numpy as np

from allocator.solvers import solve_row_with


def daqp_rows(G: np.ndarray, T: np.ndarray, w: np.ndarray, l: np.ndarray, u: np.ndarray, a: np.ndarray,
              tol: float = 1e-9) -> np.ndarray:
    import daqp

    N, n = T.shape[0], w.size
    H = np.diag(w)
    f = np.zeros(n)
    sense = np.zeros(n + 3, dtype=c_int)
    sense[n:] = 5  # equality rows
    bu = np.empty(n + 3)
    bl = np.empty(n + 3)
    bu[:n], bl[:n] = u, l
    # phase 1 data: x = [F, s], G F + s = T
    H1 = np.diag(np.concatenate([1e-12 * w, a]))
    f1 = np.zeros(n + 3)
    sense1 = np.zeros(n + 3 + 3, dtype=c_int)
    sense1[n + 3:] = 5
    bu1 = np.concatenate([u, np.full(3, 1e30), np.zeros(3)])
    bl1 = np.concatenate([l, np.full(3, -1e30), np.zeros(3)])
    out = np.empty((N, n))
    for i in range(N):
        Gi = G if G.ndim == 2 else np.ascontiguousarray(G[i])
        t = T[i]
        bu[n:] = t
        bl[n:] = t
        x, _, flag, _ = daqp.solve(H, f, Gi, bu, bl, sense)
        if flag == 1 and np.linalg.norm(Gi @ x - t) <= tol * (1 + np.linalg.norm(t)) * 10:
            out[i] = x
            continue
        A1 = np.hstack([Gi, np.eye(3)])
        bu1[n + 3:] = t
        bl1[n + 3:] = t
        y, _, flag1, _ = daqp.solve(H1, f1, A1, bu1, bl1, sense1)
        tau = Gi @ y[:n]
        bu[n:] = tau
        bl[n:] = tau
        x, _, flag, _ = daqp.solve(H, f, Gi, bu, bl, sense)
        out[i] = x if flag == 1 else y[:n]
    return out


def backend_rows(backend: str, G: np.ndarray, T: np.ndarray, w, l, u, a, tol: float = 1e-9) -> np.ndarray:
    """The project's per-row backend ``backend`` (qpsolvers solvers or cvxpy), one call per request."""
    row = solve_row_with(backend)
    N, n = T.shape[0], w.size
    out = np.full((N, n), np.nan)
    for i in range(N):
        Gi = G if G.ndim == 2 else G[i]
        x, _ = row(Gi, T[i], w, l, u, a, tol * (1 + np.linalg.norm(T[i])))
        if x is not None:
            out[i] = x
    return out
