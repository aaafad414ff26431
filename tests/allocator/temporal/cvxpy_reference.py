"""Independent references (cvxpy + Clarabel) of one causal step and of the whole horizon, written from
the problem statement (issue 22), not from the library's code: the box as explicit constraints on F,
the lexicographic least residual as phase 1, then the least effort producing phase 1's torques."""

from __future__ import annotations

import cvxpy as cp
import numpy as np

_OPTS = dict(solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12, max_iter=500)
#: Phase 2 relaxes every inequality by this much (N) so that phase 1's (solver-accurate) answer is
#: strictly feasible for it; the forces move by no more than that.
_SLACK = 1e-10


def _limits(F, Fp, dt, rate, fml, tau, eps):
    """Constraints of rate and activation between Fp (previous, expression or array) and F."""
    out = []
    if rate is not None:
        out += [F - Fp <= rate * dt + eps, Fp - F <= rate * dt + eps]
    if tau is not None:
        ad, aa = np.exp(-dt / tau[1]), np.exp(-dt / tau[0])
        # a = λF/F_max ∈ [a_p e^(−dt/τ_d), 1 − (1 − a_p) e^(−dt/τ_a)] in LR-equivalent newtons
        out += [F >= Fp * ad - eps, F <= fml - (fml - Fp) * aa + eps]
    return out


def _lexicographic(F, residual, effort, constraints, a):
    """Phase 1 the least Σ aₖ rₖ² (its produced torques τ* are unique), phase 2 the least effort
    producing τ* (a bound on the phase-1 value instead would leave the flat directions of a degenerate
    optimum loose by the square root of that bound's slack). ``constraints(eps)`` builds the box."""
    phase2 = cp.Problem(cp.Minimize(effort), constraints(0.0) + [residual == 0])
    phase2.solve(**_OPTS)
    if phase2.status == cp.OPTIMAL:
        return F.value, True
    p1 = cp.Problem(cp.Minimize(cp.sum(cp.multiply(a, cp.square(residual)))), constraints(0.0))
    p1.solve(**_OPTS)
    r1 = residual.value.copy()
    p2 = cp.Problem(cp.Minimize(effort), constraints(_SLACK) + [residual == r1])
    p2.solve(**_OPTS)
    return F.value, False


def _box(Fp, dt, l, u, rate, fml, tau):
    lo, hi = np.array(l, dtype=float), np.array(u, dtype=float)
    if rate is not None:
        lo, hi = np.maximum(lo, Fp - rate * dt), np.minimum(hi, Fp + rate * dt)
    if tau is not None:
        lo = np.maximum(lo, Fp * np.exp(-dt / tau[1]))
        hi = np.minimum(hi, fml - (fml - Fp) * np.exp(-dt / tau[0]))
    return lo, hi


def _polish(G, T, F, lo, hi, w, rho, Fp, a):
    """Crossover of an unattainable step: the muscles cvxpy left near a face (within δ N, δ tried
    from 1e-8 up) are fixed there, and the rest solve phase 1 (weighted least squares) and phase 2
    (the KKT system of the least effort at those torques) by dense linear algebra; the first δ whose
    answer is feasible and no worse in phase 1 than cvxpy's is kept. An interior-point answer alone
    is only as accurate as its phase-1 residual, which the ill-conditioned phase 2 amplifies."""
    sa = np.sqrt(a)
    p1 = lambda x: float(np.sum(a * (G @ x - T) ** 2))  # noqa: E731
    for delta in (1e-8, 1e-7, 1e-6, 1e-5, 1e-4):
        Fb = np.where(F <= lo + delta, lo, np.where(F >= hi - delta, hi, np.nan))
        free = np.isnan(Fb)
        rhs = T - G[:, ~free] @ Fb[~free]
        Gf = G[:, free]
        k = int(free.sum())
        if k:
            x, *_ = np.linalg.lstsq(sa[:, None] * Gf, sa * rhs, rcond=1e-12)
            tau = Gf @ x  # the least-residual torque of the free muscles (unique)
            K = np.block([[np.diag((1 + rho) * w[free]), Gf.T], [Gf, np.zeros((3, 3))]])
            sol, *_ = np.linalg.lstsq(K, np.concatenate([rho * w[free] * Fp[free], tau]), rcond=1e-12)
        out = Fb.copy()
        if k:
            out[free] = sol[:k]
        if (out >= lo - 1e-12).all() and (out <= hi + 1e-12).all() and p1(out) <= p1(F) * (1 + 1e-9) + 1e-15:
            return out
    return F


def step(G, T, Fp, dt, w, l, u, rho, rate=None, fml=None, tau=None, a=None):
    """One causal step: min ½Σwᵢ Fᵢ² + ½ρΣwᵢ(Fᵢ − Fp,ᵢ)² s.t. G F = T (else least residual), the box."""
    n = w.size
    a = np.ones(3) if a is None else a
    F = cp.Variable(n)

    def cons(eps):
        return [F >= l - eps, F <= u + eps] + _limits(F, Fp, dt, rate, fml, tau, eps)

    effort = 0.5 * cp.sum(cp.multiply(w, cp.square(F))) + 0.5 * rho * cp.sum(cp.multiply(w, cp.square(F - Fp)))
    x, attainable = _lexicographic(F, G @ F - T, effort, cons, a)
    if not attainable:
        lo, hi = _box(Fp, dt, l, u, rate, fml, tau)
        x = _polish(G, T, x, lo, hi, w, rho, Fp, a)
    return x, attainable


def whole(G, T, F0, dt, w, l, u, rho, rate=None, fml=None, tau=None, a=None):
    """Every step at once (G (N, 3, n)); F0 the forces before step 0."""
    N, n = T.shape[0], w.size
    a = np.ones(3) if a is None else a
    F = cp.Variable((N, n))
    prev = cp.vstack([F0[None, :], F[:-1]]) if N > 1 else F0[None, :]

    def cons(eps):
        out = [F >= l[None, :] - eps, F <= u[None, :] + eps]
        for k in range(N):
            out += _limits(F[k], prev[k], dt[k], rate, fml, tau, eps)
        return out

    effort = 0.5 * cp.sum(cp.multiply(np.tile(w, (N, 1)), cp.square(F))) + \
        0.5 * rho * cp.sum(cp.multiply(np.tile(w, (N, 1)), cp.square(F - prev)))
    residual = cp.hstack([G[k] @ F[k] - T[k] for k in range(N)])
    return _lexicographic(F, residual, effort, cons, np.tile(a, N))
