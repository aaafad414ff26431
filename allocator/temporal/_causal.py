"""The causal horizon: step t solved after step t − 1, the loop over steps compiled (numba).

Per step (W the strategy's weights, ρ the smoothing, Fₚ = Fₜ₋₁, the box lo ≤ F ≤ hi of :mod:`._box`)::

    minimise ½ Fᵀ W̃ F + cᵀF,  W̃ = (1 + ρ)W,  c = −ρ W Fₚ     s.t.  G F = T,  lo ≤ F ≤ hi

(½ Σ wᵢFᵢ² + ½ ρ Σ wᵢ (Fᵢ − Fₚ,ᵢ)² up to a constant). Each step is one call of the engine's compiled
one-row solve :func:`..formulations._qp_kernel.qp_row` (per-row bounds, linear term) inside this
module's compiled loop: no Python per step. Warm start: the multiplier ν of the previous step's
torque equation starts the next step's dual Newton solve, so a step whose active set did not change
is one Newton step (it lands exactly on the optimum of its free set).

A step the row solve does not answer (an unattainable torque, proven by its separation test; a
singular start) is handed back to Python: the engine's full lexicographic solve and certificate
(:func:`..formulations._qp_solve.solve_problem`) answer that one step and the compiled loop resumes
at the next (cold start). That solve gets the step in its completed-square form — F = F₀ + D,
F₀ = ρ/(1 + ρ) Fₚ: minimise ½ DᵀW̃D s.t. G D = T − G F₀, lo − F₀ ≤ D ≤ hi − F₀, the same problem
and the same lexicographic order (phase 1 does not depend on the weights) — because a problem
without a linear term takes the engine's facet enumeration (about 0.1 ms a row) where one with it
takes the reference (milli-seconds). Unattainable steps are the only ones that cost a Python call.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

from .._compiled import JIT, component_major, readonly
from ..formulations._qp_backends import DEFAULT_BACKEND
from ..formulations._qp_kernel import CONVERGED, qp_row, row_work_size
from ..formulations._qp_problem import BoundedQP, Tolerances
from ..formulations._qp_solve import solve_problem, statuses
from ._box import alphas, box_face, face_code, limit_codes, step_box

__all__ = ["CausalProblem", "run_causal", "MAX_ITER"]

#: Newton iterations per step (as the engine's batches).
MAX_ITER = 40


@njit(**JIT)
def _run(G, T, dt, w, wt, l, u, rate, fml, tau_a, tau_d, act_on, rho, tol, max_iter, start, prev, nu, warm, F, res,
         code, limit, work):
    """Steps start … N − 1 from ``prev`` (n,) N (updated) and the multiplier ``nu`` (3,) (the warm
    start when ``warm``; updated); writes F (N, n), ‖G F − T‖ (N,), code (N,) and the limit codes
    (N, n) of :mod:`._box`; returns the first step it hands back (N when none). ``work``
    (:func:`work_size` (n),) scratch.

    Newton's target per step is the engine's (:func:`..formulations._qp_engine.newton_target`):
    tol·‖T‖ plus the rounding of G F at the step's pull Σ ‖gᵢ‖ (|loᵢ| + min(|cᵢ|/w̃ᵢ, |hiᵢ|));
    the residual accepted at the iteration limit is tol·(1 + ‖T‖)."""
    n = w.size
    N = T.shape[0]
    shared = G.shape[2] == 1
    lo, hi, c = work[0:n], work[n:2 * n], work[2 * n:3 * n]
    Tk = work[3 * n:3 * n + 3]
    Fk = work[3 * n + 3:4 * n + 3]
    lc, hc = work[4 * n + 3:5 * n + 3], work[5 * n + 3:6 * n + 3]
    gn = work[6 * n + 3:7 * n + 3]
    row = work[7 * n + 3:]
    eps100 = 100 * 2.220446049250313e-16
    last_dt = -1.0
    aa = ad = 0.0
    for k in range(start, N):
        gk = 0 if shared else k
        if dt[k] != last_dt:  # the decay factors change with dt only (a constant rate: two exps in all)
            aa, ad = alphas(dt[k], tau_a, tau_d)
            last_dt = dt[k]
        pull = 0.0
        for i in range(n):
            a, b, x, y = box_face(i, prev, dt[k], l, u, rate, fml, aa, ad, act_on)
            lo[i], hi[i], lc[i], hc[i] = a, b, x, y
            c[i] = -rho * w[i] * prev[i]
            if shared and k > start:
                g = gn[i]
            else:
                g = math.sqrt(G[0, i, gk] ** 2 + G[1, i, gk] ** 2 + G[2, i, gk] ** 2)
                gn[i] = g
            pull += g * (abs(a) + min(abs(c[i]) / wt[i], abs(b)))
        Tk[0], Tk[1], Tk[2] = T[k, 0], T[k, 1], T[k, 2]
        tn = math.sqrt(Tk[0] * Tk[0] + Tk[1] * Tk[1] + Tk[2] * Tk[2])
        r, cd = qp_row(G, gk, Tk, wt, lo, hi, c, tol * tn + eps100 * pull, tol * (1.0 + tn), max_iter, True, nu,
                       warm, Fk, row)
        if cd != CONVERGED:
            return k
        for i in range(n):
            F[k, i] = Fk[i]
            prev[i] = Fk[i]
            limit[k, i] = face_code(Fk[i], lo[i], hi[i], int(lc[i]), int(hc[i]), l[i], u[i], tol)
        res[k] = r
        code[k] = 0
        warm = True
    return N


class CausalProblem:
    """One causal sequence: G (N|1, 3, n) mm, T (N, 3) N·mm, dt (N,) s, the strategy's weights w,
    bounds l, u (n,) N, axis weights a (3,), tolerance (N), smoothing ρ, rate r (n,) N/s (inf = none),
    F_max/λ (n,) N and (τ_act, τ_deact) s or None."""

    def __init__(self, G, T, dt, w, l, u, a, tol, rho, rate, fml, tau_s, backend=DEFAULT_BACKEND):
        self.G = component_major(G)
        self.G_rows = G
        self.T = readonly(T)
        N, n = self.T.shape[0], G.shape[2]
        self.dt = readonly(np.full(N, math.inf) if dt is None else dt)
        self.w, self.l, self.u, self.a = readonly(w), readonly(l), readonly(u), readonly(a)
        self.tol, self.rho = float(tol), float(rho)
        self.wt = readonly((1.0 + self.rho) * self.w)
        self.rf = self.rho / (1.0 + self.rho)
        self.rate = readonly(np.full(n, math.inf) if rate is None else rate)
        self.fml = readonly(fml)
        self.act_on = tau_s is not None
        self.tau_a, self.tau_d = (float(tau_s[0]), float(tau_s[1])) if tau_s is not None else (1.0, 1.0)
        self.backend = backend
        self.scale = 1.0 + np.linalg.norm(self.T, axis=1)

    @property
    def limited(self) -> bool:
        return self.act_on or bool(np.isfinite(self.rate).any())


def work_size(n: int) -> int:
    return 7 * n + 3 + row_work_size(n)


def run_causal(p: CausalProblem, initial: np.ndarray, nu: np.ndarray | None = None):
    """Every step of ``p`` from ``initial`` (n,) N (the forces before the first step) with the warm-start
    multiplier ``nu`` (3,) or None. Returns (F (N, n) N, status (N,) object, backend (N,) object,
    certificate (N,), limit codes (N, n) int8, ν after the last step (None when that step was the
    engine's), elapsed s)."""
    t0 = time.perf_counter()
    N, n = p.T.shape[0], p.w.size
    F = np.empty((N, n))
    res = np.empty(N)
    code = np.zeros(N, dtype=np.int8)
    limit = np.zeros((N, n), dtype=np.int8)
    status = np.empty(N, dtype=object)
    status.fill("optimal")
    backend = np.empty(N, dtype=object)
    backend.fill(DEFAULT_BACKEND)
    cert = np.empty(N)
    prev = np.array(initial, dtype=float)
    v = np.zeros(3) if nu is None else np.array(nu, dtype=float)
    warm = nu is not None
    work = np.empty(work_size(n))
    compiled = p.backend == DEFAULT_BACKEND
    k = 0
    slow: list[int] = []
    while k < N:
        if compiled:
            k = _run(p.G, p.T, p.dt, p.w, p.wt, p.l, p.u, p.rate, p.fml, p.tau_a, p.tau_d, p.act_on, p.rho, p.tol,
                     MAX_ITER, k, prev, v, warm, F, res, code, limit, work)
            if k >= N:
                break
        slow.append(k)
        F[k], status[k], backend[k], cert[k] = _engine_step(p, k, prev)
        tau = (p.tau_a, p.tau_d) if p.act_on else None
        limit[k] = limit_codes(F[k][None], prev, p.dt[k:k + 1], p.l, p.u, p.rate, p.fml, tau, p.tol)[0]
        prev[:] = F[k]
        warm = False  # the engine's answer carries no multiplier: the next step starts cold
        k += 1
    fast = np.ones(N, dtype=bool)
    fast[slow] = False
    cert[fast] = res[fast] / p.scale[fast]
    last_nu = v if (N and fast[-1]) else None
    return F, status, backend, cert, limit, last_nu, time.perf_counter() - t0


def _engine_step(p: CausalProblem, k: int, prev: np.ndarray):
    """Step k by the engine's full lexicographic solve, in the completed-square form (module docstring)."""
    n = p.w.size
    lo, hi = step_box(prev, float(p.dt[k]), p.l, p.u, p.rate, p.fml, (p.tau_a, p.tau_d) if p.act_on else None)
    f0 = p.rf * prev
    Gk = p.G_rows[0 if p.G_rows.shape[0] == 1 else k]
    Ts = p.T[k] - Gk @ f0
    tol = Tolerances.from_strategy(p.tol)
    sol = solve_problem(BoundedQP(Gk[None], Ts[None], p.wt, lo - f0, hi - f0, p.a, tol), p.backend)
    # F₀ + D lies in [lo, hi] up to one rounding of the sum, which the clamp removes (nothing else)
    F = np.minimum(np.maximum(f0 + sol.forces[0], lo), hi)
    return F, statuses(sol)[0], sol.backend[0], float(sol.certificate[0])


