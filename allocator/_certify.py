"""Optimality certificates for the bounded QP, computed from the forces alone (solver-independent).

For ``min ½ Σ wᵢFᵢ²  s.t.  G F = τ, l ≤ F ≤ u`` the KKT conditions are: primal feasibility; and a
multiplier ν ∈ R³ with ``wᵢFᵢ = gᵢ·ν`` on free muscles, ``wᵢFᵢ − gᵢ·ν ≥ 0`` at a lower bound and
``≤ 0`` at an upper bound (a muscle pinned by ``l = u`` has no sign condition). ν is recovered by least squares on the free muscles. For an unattainable
torque (lexicographic problem) τ is the least-residual torque and phase 1 must also hold: with
``d = a ⊙ (G F − T)`` (``a`` the axis weights), ``gᵢ·d ≥ 0`` at a lower bound, ``≤ 0`` at an upper bound
and ``= 0`` for free muscles.

:func:`kkt_violation` returns a dimensionless violation: torque terms divided by 1 + ‖T‖ (N·mm),
force/multiplier terms by 1 + max |wᵢFᵢ| (N), bound terms by 1 + max |u| (N).
"""

from __future__ import annotations

import numpy as np

__all__ = ["kkt_violation"]


def kkt_violation(
    G: np.ndarray,
    T: np.ndarray,
    F: np.ndarray,
    w: np.ndarray,
    l: np.ndarray,
    u: np.ndarray,
    axis_weights: np.ndarray | None = None,
    *,
    attainable: bool = True,
    tol: float = 1e-9,
) -> float:
    """Largest relative KKT violation of F for one row (G (3, n), T (3,), F (n,))."""
    a = np.ones(3) if axis_weights is None else axis_weights
    Tn = 1.0 + float(np.linalg.norm(T))
    fscale = 1.0 + float(np.max(np.abs(w * F)))
    bscale = 1.0 + float(np.max(np.abs(np.where(np.isfinite(u), u, 0.0))))
    viol = [float(max(np.max(l - F), np.max(F - u), 0.0)) / bscale]
    span = np.maximum(u - l, 0.0)
    # A muscle pinned by lower == upper has a multiplier of either sign: it takes part in no sign test.
    pinned = span <= tol * (1.0 + np.abs(u))
    at_l = ((F - l) <= tol * (1.0 + span)) & ~pinned
    at_u = ((u - F) <= tol * (1.0 + span)) & ~at_l & ~pinned
    free = ~(at_l | at_u | pinned)
    produced = G @ F
    if attainable:
        viol.append(float(np.linalg.norm(produced - T)) / Tn)
    else:
        d = a * (produced - T)
        grad = G.T @ d  # ∂/∂F of ½ Σ a (G F − T)²
        gscale = 1.0 + float(np.linalg.norm(G, axis=0).max() * np.linalg.norm(d))
        viol.append(float(np.max(np.abs(grad[free]), initial=0.0)) / gscale)
        viol.append(float(np.max(-grad[at_l], initial=0.0)) / gscale)
        viol.append(float(np.max(grad[at_u], initial=0.0)) / gscale)
    if not attainable:
        # On the least-residual face ν is only defined up to the face normal; the bounds that phase 1
        # forces are certified above, so only muscles phase 1 left undetermined (gᵢ·d = 0) count here.
        d = a * (produced - T)
        grad = G.T @ d
        gscale = 1.0 + float(np.linalg.norm(G, axis=0).max() * np.linalg.norm(d))
        undetermined = np.abs(grad) <= 1e-7 * gscale
        at_l, at_u = at_l & undetermined, at_u & undetermined
    viol.append(_multiplier_violation(G, w * F, free, at_l, at_u) / fscale)
    return max(viol)


def _multiplier_violation(G: np.ndarray, wF: np.ndarray, free: np.ndarray, at_l: np.ndarray, at_u: np.ndarray) -> float:
    """min over ν of the largest violation of wF = Gᵀν (free), wF − Gᵀν ≥ 0 (lower), ≤ 0 (upper).

    With three independent free columns ν is unique (least squares). Otherwise ν has freedom the
    sign conditions may need, so the smallest violation is found by a small LP (HiGHS)."""
    Gf = G[:, free]
    if free.sum() >= 3 and np.linalg.matrix_rank(Gf) == 3:
        nu, *_ = np.linalg.lstsq(Gf.T, wF[free], rcond=None)
        mu = wF - G.T @ nu
        return max(
            float(np.max(np.abs(mu[free]), initial=0.0)),
            float(np.max(-mu[at_l], initial=0.0)),
            float(np.max(mu[at_u], initial=0.0)),
        )
    from scipy.optimize import linprog

    rows, rhs = [], []
    for i in np.flatnonzero(free):  # |wF_i − g_i·ν| ≤ s
        rows += [np.append(-G[:, i], -1.0), np.append(G[:, i], -1.0)]
        rhs += [-wF[i], wF[i]]
    for i in np.flatnonzero(at_l):  # g_i·ν − wF_i ≤ s
        rows.append(np.append(G[:, i], -1.0))
        rhs.append(wF[i])
    for i in np.flatnonzero(at_u):  # wF_i − g_i·ν ≤ s
        rows.append(np.append(-G[:, i], -1.0))
        rhs.append(-wF[i])
    if not rows:
        return 0.0
    res = linprog(np.array([0, 0, 0, 1.0]), A_ub=np.array(rows), b_ub=np.array(rhs),
                  bounds=[(None, None)] * 3 + [(0, None)], method="highs")
    return float(res.fun) if res.status == 0 else float("inf")
