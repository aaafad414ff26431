"""The one implementation of the two-phase (lexicographic) solve of one row, for every per-row solver.

A solver contributes two primitives on the muscles that can move (pinned ones, l = u, are
eliminated before; G (r, k) with r ≤ 3 rows, forces in N):

* ``effort(G, τ, w, l, u, c)`` → argmin ½ Σ wᵢxᵢ² + Σ cᵢxᵢ  s.t.  G x = τ,  l ≤ x ≤ u   (None: no
  answer; c (k,) 1/N the linear term, None for zero);
* ``least_residual(G, T, a, l, u)`` → some argmin Σₖ aₖ (G x − T)ₖ²  s.t.  l ≤ x ≤ u.

:func:`two_phase` runs: effort on T (attainable torques end there); else the least residual gives
τ* = G x (unique); the phase-1 gradient γ = Gᵀ(a ⊙ (τ* − T)) fixes every muscle with γᵢ ≠ 0 at the
bound it points to, for every phase-1 solution (certificate thresholds, :func:`allocator._certify.phase1_violation`);
the remaining muscles R solve G_R x_R = τ* − G_fix F_fix: uniquely when G_R has independent columns
(least squares), otherwise by ``effort`` on those equations projected onto range(G_R) (full row rank,
so no solver sees a redundant equality). Every primitive answer goes through :func:`accept` first.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from scipy.linalg import orth

from .._certify import THRESHOLDS, near_bounds, phase1_violation, safe_norm

__all__ = ["Primitives", "two_phase", "accept"]


class Primitives(Protocol):
    name: str

    def effort(self, G: np.ndarray, tau: np.ndarray, w: np.ndarray, l: np.ndarray, u: np.ndarray,
               c: np.ndarray | None = None) -> np.ndarray | None: ...

    def least_residual(self, G: np.ndarray, T: np.ndarray, a: np.ndarray, l: np.ndarray, u: np.ndarray) -> np.ndarray | None: ...


def accept(x, l: np.ndarray, u: np.ndarray) -> np.ndarray | None:
    """A solver's answer rounded onto the box, or None when it is garbage: not an (k,) array of finite
    numbers, or outside the box by more than ``THRESHOLDS.bound`` × (1 + box width) (that is not
    rounding, and must not be clipped into a plausible-looking answer)."""
    if x is None:
        return None
    try:
        x = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        return None
    if x.shape != l.shape or not np.all(np.isfinite(x)):
        return None
    slack = THRESHOLDS.bound * (1.0 + (u - l))
    if np.any(x < l - slack) or np.any(x > u + slack):
        return None
    return np.clip(x, l, u)


def _effort(p: Primitives, G, tau, w, l, u, c=None) -> np.ndarray | None:
    # (Scaling to x̃ = √w ⊙ x was measured worse: the torque error of x̃ is magnified by 1/√w.)
    return accept(p.effort(G, tau, w, l, u, c), l, u)


def two_phase(p: Primitives, G: np.ndarray, T: np.ndarray, w: np.ndarray, l: np.ndarray, u: np.ndarray,
              a: np.ndarray, torque_tol: float, c: np.ndarray | None = None) -> tuple[np.ndarray | None, bool]:
    """Lexicographic solution of one row with no pinned muscle (G (3, k), T (3,) N·mm; ``torque_tol``
    absolute, N·mm; c (k,) 1/N the linear term of phase 2, None for zero). Returns (x or None,
    attainable)."""
    if c is not None and not np.any(c):
        c = None
    x = _effort(p, G, T, w, l, u, c)
    if x is not None and safe_norm(G @ x - T) <= torque_tol:
        return x, True
    y = accept(p.least_residual(G, T, a, l, u), l, u)
    if y is None:
        return None, False
    tau = G @ y
    if safe_norm(tau - T) <= torque_tol:
        # Attainable after all (effort failed on T itself, a rounding-level boundary case): least
        # effort for τ* = G y, which y proves attainable; y itself if that fails (the certificate judges).
        x2 = _effort(p, G, tau, w, l, u, c)
        good = x2 is not None and safe_norm(G @ x2 - T) <= torque_tol
        return (x2 if good else y), True
    F = y.copy()
    _, undetermined = phase1_violation(G, T[:, None], y[:, None], l, u, a, 0.0)
    undetermined = undetermined[:, 0]
    near_l, near_u, _ = near_bounds(y[:, None], l, u, 0.0)
    # A muscle the solver left strictly inside its box has γᵢ = 0 at the optimum (rounding of a
    # barely-outside T can make it look otherwise): phase 2 may move it.
    undetermined |= ~near_l[:, 0] & ~near_u[:, 0]
    gamma = G.T @ (a * (tau - T))
    F[~undetermined & (gamma > 0)] = l[~undetermined & (gamma > 0)]
    F[~undetermined & (gamma < 0)] = u[~undetermined & (gamma < 0)]
    R = np.flatnonzero(undetermined)
    if R.size == 0:
        return F, False
    rest = np.flatnonzero(~undetermined)
    rhs = tau - G[:, rest] @ F[rest]
    GR = G[:, R]
    scale = max(1.0, float(np.abs(GR).max()))
    if np.linalg.matrix_rank(GR, tol=1e-10 * scale) == R.size:
        xr, *_ = np.linalg.lstsq(GR, rhs, rcond=None)
        xr = accept(xr, l[R], u[R])
        if xr is not None:
            F[R] = xr
            return F, False
    Q = orth(GR, rcond=1e-10)
    xr = _effort(p, Q.T @ GR, Q.T @ rhs, w[R], l[R], u[R], None if c is None else c[R])
    if xr is not None:
        F[R] = xr
    return F, False
