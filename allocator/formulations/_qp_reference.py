"""Reference solution of one row of the lexicographic bounded QP (used for rows the vectorised engine
does not certify: unattainable torques and degenerate boundary cases).

Phase 1 — least torque error: ``min Σ aₖ (G F − T)ₖ²  s.t. l ≤ F ≤ u`` by bounded-variable least
squares (scipy's BVLS, an exact active-set method). Its produced torque τ* = G F is unique.
Phase 2 — least effort among phase-1 solutions: ``min ½ Σ wᵢFᵢ²  s.t. G F = τ*, l ≤ F ≤ u``. The
phase-1 gradient gᵢ·d (d = a ⊙ (τ* − T)) fixes every muscle with gᵢ·d ≠ 0 at the bound it points to, for
every phase-1 solution (muscles strictly inside their box in the BVLS solution are never fixed: their
gᵢ·d is zero); the remaining muscles R solve ``G_R F_R = τ* − G_fix F_fix``: uniquely when
G_R has full column rank, otherwise by the dual active-set QP ``daqp`` on the equations projected onto
range(G_R) (full row rank, so no redundant equality reaches the solver).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import orth
from scipy.optimize import lsq_linear

__all__ = ["lexicographic_row"]


def _daqp(P: np.ndarray, A: np.ndarray, b: np.ndarray, l: np.ndarray, u: np.ndarray) -> np.ndarray | None:
    from qpsolvers import Problem, solve_problem

    prob = Problem(P=P, q=np.zeros(P.shape[0]), A=A, b=b, lb=l, ub=u)
    # daqp's default primal tolerance (1e-6) lets bounds be violated by that much; the reference must be exact.
    sol = solve_problem(prob, solver="daqp", primal_tol=1e-12)
    if sol.found and sol.x is not None and np.all(np.isfinite(sol.x)):
        return np.asarray(sol.x, dtype=float)
    prob = Problem(P=P, q=np.zeros(P.shape[0]), A=A, b=b, lb=l, ub=u)
    sol = solve_problem(prob, solver="clarabel", tol_feas=1e-12, tol_gap_abs=1e-12, tol_gap_rel=1e-12)
    if sol.found and sol.x is not None and np.all(np.isfinite(sol.x)):
        return np.clip(np.asarray(sol.x, dtype=float), l, u)
    return None


def lexicographic_row(
    G: np.ndarray, T: np.ndarray, w: np.ndarray, l: np.ndarray, u: np.ndarray, a: np.ndarray, tol: float
) -> tuple[np.ndarray, bool, str]:
    """Return (F, attainable, backend) for G (3, n), T (3,); ``tol`` is the absolute torque tolerance."""
    n = w.size
    F = l.copy()
    var = u - l > 0
    sa = np.sqrt(a)
    fixed_torque = G[:, ~var] @ l[~var]
    if var.any():
        res = lsq_linear(
            sa[:, None] * G[:, var], sa * (T - fixed_torque), bounds=(l[var], u[var]), method="bvls", tol=1e-15,
            max_iter=1000,
        )
        F[var] = np.clip(res.x, l[var], u[var])
    tau = G @ F
    attainable = bool(np.linalg.norm(tau - T) <= tol)
    if attainable:
        tau = T
        undetermined = var.copy()
    else:
        d = a * (tau - T)
        g = G.T @ d
        gscale = np.linalg.norm(G, axis=0) * np.linalg.norm(d)
        # Muscles BVLS left strictly inside their box have gᵢ·d = 0 exactly (its optimality); the
        # rounding of d can make that look nonzero when T is barely outside, so they count as
        # undetermined whatever the threshold says.
        inside = (F > l + 1e-12 * (1 + u - l)) & (F < u - 1e-12 * (1 + u - l))
        undetermined = var & ((np.abs(g) <= 1e-9 * np.maximum(gscale, 1e-300)) | inside)
        F[var & (g > 0) & ~undetermined] = l[var & (g > 0) & ~undetermined]
        F[var & (g < 0) & ~undetermined] = u[var & (g < 0) & ~undetermined]
    R = np.flatnonzero(undetermined)
    backend = "bvls"
    if R.size:
        rest = np.setdiff1d(np.arange(n), R)
        rhs = tau - G[:, rest] @ F[rest]
        GR = G[:, R]
        rank = np.linalg.matrix_rank(GR, tol=1e-10 * max(1.0, np.abs(GR).max()))
        if rank == R.size:
            x, *_ = np.linalg.lstsq(GR, rhs, rcond=None)
            if np.all(x >= l[R] - 1e-12) and np.all(x <= u[R] + 1e-12):
                F[R] = np.clip(x, l[R], u[R])
                return F, attainable, "bvls+lstsq"
        Q = orth(GR, rcond=1e-10)
        x = _daqp(np.diag(w[R]), Q.T @ GR, Q.T @ rhs, l[R], u[R])
        if x is not None:
            F[R] = x
            backend = "bvls+daqp"
    return F, attainable, backend
