"""The linear and min–max recruitment criteria for any number of muscles: HiGHS (through
``scipy.optimize.linprog``) per row, then the tie-break, each row certified by LP duality.

Per row, with H (3, n) in activation units (mm per unit of a), T (3,) N·mm, 0 ≤ l ≤ u, w > 0:

* ``linear``:  minimise Σ wᵢaᵢ  s.t.  H a = T,  l ≤ a ≤ u;
* ``min_max``: minimise t       s.t.  H a = T,  l ≤ a ≤ u,  wᵢaᵢ − t ≤ 0.

Polynomial in the muscle count (HiGHS's simplex / interior point), where the vertex enumeration of
:mod:`._recruitment_lp` visits C(n, 3)·2ⁿ⁻³ or C(n, 2)·3ⁿ⁻² candidates per row (16 muscles: 10–25 s
and gigabytes per row). The enumeration stays the path for up to ``ENUMERATE_MAX`` muscles, where it is
measured faster (``python -m benchmarks.recruitment``).

Tie-break: the least Σ aᵢ² on the optimal face, a strictly convex QP solved by daqp (a dual
active-set method, exact on the degenerate face), with the face written as
Σ wᵢaᵢ ≤ φ*(1 + 1e-10) + 1e-300 (``linear``) or wᵢaᵢ ≤ φ*(1 + 1e-10) (``min_max``).

Certificate (from HiGHS's multipliers, recomputed here): the relative violation of dual feasibility
(the reduced costs' signs at each bound, stationarity) and the relative duality gap of the LP, and
for the tie-broken answer its torque residual, box and criterion excess over φ*. The row is
certified when all are ≤ the caller's threshold; otherwise it is left to the reference.
"""

from __future__ import annotations

import numpy as np

__all__ = ["highs_rows", "ENUMERATE_MAX"]

#: Muscle counts up to which the vertex enumeration is used (measured faster for six muscles).
ENUMERATE_MAX = 6
_SLACK = 1e-10


def _lp(criterion: str, H: np.ndarray, T: np.ndarray, w: np.ndarray, l: np.ndarray, u: np.ndarray):
    """(value, x (n,), dual certificate) of the LP, or None when HiGHS finds no optimum."""
    from scipy.optimize import linprog

    n = w.size
    if criterion == "linear":
        c, A_eq, A_ub, b_ub = w, H, None, None
        bounds = np.column_stack([l, u])
    else:
        c = np.r_[np.zeros(n), 1.0]
        A_eq = np.hstack([H, np.zeros((3, 1))])
        A_ub, b_ub = np.hstack([np.diag(w), -np.ones((n, 1))]), np.zeros(n)
        bounds = np.vstack([np.column_stack([l, u]), [-np.inf, np.inf]])
    r = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=T, bounds=bounds, method="highs")
    if r.status != 0 or r.x is None:
        return None
    y = r.eqlin.marginals
    zl, zu = r.lower.marginals, r.upper.marginals
    yu = r.ineqlin.marginals if A_ub is not None else np.zeros(0)
    # Stationarity c = A_eqᵀy + A_ubᵀyu + zl + zu with yu ≤ 0, zl ≥ 0, zu ≤ 0 (scipy's signs), each term
    # relative to the magnitude of what it sums; the gap c·x − (b·y + b_ub·yu + l·zl + u·zu) relative
    # to |c|·|x| + the dual objective's terms.
    grad = A_eq.T @ y + (A_ub.T @ yu if A_ub is not None else 0.0) + zl + zu
    mag = np.abs(A_eq.T) @ np.abs(y) + (np.abs(A_ub.T) @ np.abs(yu) if A_ub is not None else 0.0) + np.abs(zl) + np.abs(zu) + np.abs(c)
    stat = float(np.max(np.abs(c - grad) / np.maximum(mag, 1e-300)))
    signs = max(float(np.max(-zl, initial=0.0)), float(np.max(zu, initial=0.0)), float(np.max(yu, initial=0.0)))
    lo, hi = bounds[:, 0], bounds[:, 1]
    dual = T @ y + (b_ub @ yu if A_ub is not None else 0.0) + np.sum(np.where(np.isfinite(lo), lo, 0.0) * zl) \
        + np.sum(np.where(np.isfinite(hi), hi, 0.0) * zu)
    dmag = np.abs(T) @ np.abs(y) + np.sum(np.where(np.isfinite(lo), np.abs(lo), 0.0) * np.abs(zl)) \
        + np.sum(np.where(np.isfinite(hi), np.abs(hi), 0.0) * np.abs(zu)) + abs(float(r.fun))
    gap = abs(float(r.fun) - float(dual)) / max(dmag, 1e-300)
    smag = max(float(np.max(mag)), 1e-300)
    return float(r.fun), r.x[:n], max(stat, signs / smag, gap)


def _tie_break(criterion: str, H, T, w, l, u, value: float):
    from qpsolvers import solve_qp

    n = w.size
    cap = value * (1.0 + _SLACK) + 1e-300
    if criterion == "linear":
        G, h = w[None, :], np.array([cap])
        ub = u
    else:
        G, h = None, None
        ub = np.minimum(u, cap / w)  # the face wᵢaᵢ ≤ φ* is a box
    return solve_qp(np.eye(n), np.zeros(n), G, h, H, T, l, np.maximum(ub, l), solver="daqp")


def highs_rows(criterion: str, H: np.ndarray, T: np.ndarray, w: np.ndarray, l: np.ndarray, u: np.ndarray,
               torque_tol: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Rows H (N|1, 3, n), T (N, 3), bounds (n,), ``torque_tol`` (N,) N·mm absolute.
    Returns (a (N, n), value (N,) inf where not solved, certificate (N,), solved (N,))."""
    N, n = T.shape[0], H.shape[2]
    A = np.full((N, n), np.nan)
    val = np.full(N, np.inf)
    cert = np.full(N, np.inf)
    for i in range(N):
        Hi = H[0] if H.shape[0] == 1 else H[i]
        if not np.any(T[i]) and not np.any(l):
            A[i], val[i], cert[i] = 0.0, 0.0, 0.0  # T = 0 with l = 0: a = 0 exactly
            continue
        lp = _lp(criterion, Hi, T[i], w, l, u)
        if lp is None:
            continue  # infeasible (T unattainable): the caller's least-residual path
        value, x, dual_cert = lp
        a = _tie_break(criterion, Hi, T[i], w, l, u, value)
        if a is None:
            continue  # HiGHS's vertex alone need not be the least-norm point: the reference decides
        a = np.clip(a, l, u)
        phi = float(w @ a) if criterion == "linear" else float(np.max(w * a))
        excess = max(phi - value, 0.0) / max(abs(value), 1e-300)
        resid = float(np.linalg.norm(Hi @ a - T[i]))
        rounding = 8 * (n + 3) * np.finfo(float).eps * float(np.linalg.norm(np.abs(Hi) @ np.abs(a)))
        torque = 0.0 if resid <= torque_tol[i] + rounding else np.inf
        A[i], val[i], cert[i] = a, phi, max(dual_cert, excess, torque)
    solved = np.isfinite(cert)
    return A, val, cert, solved
