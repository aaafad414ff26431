"""The causal horizon: step t solved after step t − 1, the loop over steps compiled (numba).

Per step (W the strategy's weights, ρ the smoothing, Fₚ = Fₜ₋₁, the box of :mod:`._box`)::

    minimise ½ Fᵀ(1 + ρ)W F − ρ (W Fₚ)ᵀ F     s.t.  G F = T,  lo ≤ F ≤ hi

Completing the square with F₀ = ρ/(1 + ρ) Fₚ and F = F₀ + D makes it the engine's own problem:
minimise ½ Dᵀ W̃ D, W̃ = (1 + ρ)W, s.t. G D = T − G F₀, lo − F₀ ≤ D ≤ hi − F₀ — the same
lexicographic bounded QP (phase 1, the least torque error, does not depend on the weights), so every
step is solved by the engine's compiled row solve (:func:`.._qp_kernel._newton_row`, the one
production solve of the bounded QP) inside this module's compiled loop, with no Python per step.

Warm start (wls-alloc's): each step first tries the previous step's active set — the muscles at a
face stay there, the others solve the 3×3 system J_S ν = T − Σ_bound gᵢ Dᵢ; when the resulting
forces satisfy every KKT sign and box condition and produce T within the Newton target, that is the
unique optimum (strictly convex QP) and the step is done in one 3×3 solve. Otherwise the cold
Newton solve runs. A step neither answers (an unattainable torque: the kernel proves it and stops;
a singular start) is handed back to Python: the engine's full lexicographic solve and certificate
(:func:`..formulations._qp_solve.solve_problem`) answer that one step, and the compiled loop resumes
at the next. Unattainable steps are the only ones that cost a Python call.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

from .._compiled import INLINE, JIT, component_major, readonly
from ..formulations._qp_backends import DEFAULT_BACKEND
from ..formulations._qp_kernel import CONVERGED, _cofactors, _newton_row
from ..formulations._qp_problem import BoundedQP, Tolerances
from ..formulations._qp_solve import solve_problem, statuses
from ._box import box_face

__all__ = ["CausalProblem", "run_causal", "MAX_ITER"]

#: Newton iterations per step (as the engine's batches).
MAX_ITER = 40
#: Relative determinant below which the warm-start piece counts as singular (as the kernel's).
_DET_REL = 1e-9


@njit(**INLINE)
def _piece(G, gk, Ts, iw, lo, hi, side, target, D):
    """The previous active set's solution of the shifted step, in D; True when it is the optimum."""
    n = iw.size
    j00 = j01 = j02 = j11 = j12 = j22 = 0.0
    bx, by, bz = Ts[0], Ts[1], Ts[2]
    for i in range(n):
        a, b, c = G[0, i, gk], G[1, i, gk], G[2, i, gk]
        s = side[i]
        if s == 0:
            wi = iw[i]
            j00 += a * a * wi
            j01 += a * b * wi
            j02 += a * c * wi
            j11 += b * b * wi
            j12 += b * c * wi
            j22 += c * c * wi
        else:
            d = lo[i] if s < 0 else hi[i]
            D[i] = d
            bx -= a * d
            by -= b * d
            bz -= c * d
    (c00, c01, c02, c11, c12, c22), det = _cofactors((j00, j01, j02, j11, j12, j22))
    t3 = max((j00 + j11 + j22) / 3.0, 1e-300)
    if not det > _DET_REL * t3 * t3 * t3:
        return False
    nx = (c00 * bx + c01 * by + c02 * bz) / det
    ny = (c01 * bx + c11 * by + c12 * bz) / det
    nz = (c02 * bx + c12 * by + c22 * bz) / det
    rx, ry, rz = -Ts[0], -Ts[1], -Ts[2]
    for i in range(n):
        a, b, c = G[0, i, gk], G[1, i, gk], G[2, i, gk]
        z = (a * nx + b * ny + c * nz) * iw[i]
        s = side[i]
        pinned = not hi[i] > lo[i]
        if s == 0:
            if z < lo[i] or z > hi[i]:
                return False
            D[i] = z
        elif not pinned and ((s < 0 and z > lo[i]) or (s > 0 and z < hi[i])):
            return False  # a bound muscle's multiplier has the wrong sign: it would leave its face
        rx += a * D[i]
        ry += b * D[i]
        rz += c * D[i]
    return rx * rx + ry * ry + rz * rz <= target * target


@njit(**INLINE)
def _shift(G, gk, Tk, prev, dt, l, u, rate, fml, tau_a, tau_d, act_on, rf, lo, hi, f0, Ts):
    """The step's box (lo, hi), centre F₀ = ρ/(1+ρ) Fₚ and shifted problem: bounds lo − F₀, hi − F₀
    (in place), torque Ts = T − G F₀."""
    tx, ty, tz = Tk[0], Tk[1], Tk[2]
    for i in range(l.size):
        a, b, _, _ = box_face(i, prev, dt, l, u, rate, fml, tau_a, tau_d, act_on)
        c = rf * prev[i]
        f0[i] = c
        lo[i] = a - c
        hi[i] = b - c
        tx -= G[0, i, gk] * c
        ty -= G[1, i, gk] * c
        tz -= G[2, i, gk] * c
    Ts[0], Ts[1], Ts[2] = tx, ty, tz


@njit(**JIT)
def _shift_one(G, gk, Tk, prev, dt, l, u, rate, fml, tau_a, tau_d, act_on, rf, lo, hi, f0, Ts):
    _shift(G, gk, Tk, prev, dt, l, u, rate, fml, tau_a, tau_d, act_on, rf, lo, hi, f0, Ts)


@njit(**JIT)
def _run(G, T, dt, wt, l, u, rate, fml, tau_a, tau_d, act_on, rf, target, accept, max_iter, start, prev, side,
         warm, F, res, code, work):
    """Steps start … N − 1 from ``prev`` (n,) (updated) with warm-start set ``side`` (n,) int8 (−1 at
    lo, 0 free, +1 at hi; used when ``warm``); returns the first step it hands back (N when none).
    ``work`` (14n + 6,) scratch."""
    n = wt.size
    N = T.shape[0]
    shared = G.shape[2] == 1
    z, z1, F1, D, iw = work[0:n], work[n:2 * n], work[2 * n:3 * n], work[3 * n:4 * n], work[4 * n:5 * n]
    ev, dv = work[5 * n:7 * n], work[7 * n:9 * n]
    lo, hi, f0 = work[9 * n:10 * n], work[10 * n:11 * n], work[11 * n:12 * n]
    Tk, Ts = work[14 * n:14 * n + 3], work[14 * n + 3:14 * n + 6]
    for i in range(n):
        iw[i] = 1.0 / wt[i]
    for k in range(start, N):
        gk = 0 if shared else k
        Tk[0], Tk[1], Tk[2] = T[k, 0], T[k, 1], T[k, 2]
        _shift(G, gk, Tk, prev, dt[k], l, u, rate, fml, tau_a, tau_d, act_on, rf, lo, hi, f0, Ts)
        done = warm and _piece(G, gk, Ts, iw, lo, hi, side, target[k], D)
        if not done:
            _, c = _newton_row(G, gk, Ts, wt, iw, lo, hi, target[k], accept[k], max_iter, True, D, z, z1, F1, ev, dv)
            if c != CONVERGED:
                return k
        rx, ry, rz = -T[k, 0], -T[k, 1], -T[k, 2]
        for i in range(n):
            # F₀ + D is in [lo, hi] + F₀ up to one rounding; the clamp removes that rounding only
            f = min(max(f0[i] + D[i], f0[i] + lo[i]), f0[i] + hi[i])
            F[k, i] = f
            prev[i] = f
            side[i] = -1 if D[i] <= lo[i] else (1 if D[i] >= hi[i] else 0)
            rx += G[0, i, gk] * f
            ry += G[1, i, gk] * f
            rz += G[2, i, gk] * f
        res[k] = math.sqrt(rx * rx + ry * ry + rz * rz)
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
        # Newton's target as the engine's (tol·‖T‖, scale-free) plus the rounding of G F₀ and of the
        # bounds when they are not at zero; the tolerance accepted at the iteration limit.
        gn = np.sqrt(np.sum(G * G, axis=1)) @ np.maximum(np.abs(self.l), np.abs(self.u))  # (N|1,)
        shift = 100 * np.finfo(float).eps * gn if (np.any(self.l) or self.rho > 0 or self.limited) else 0.0
        self.target = readonly(np.broadcast_to(self.tol * (self.scale - 1.0) + shift, (N,)))
        self.accept = readonly(self.tol * self.scale)

    @property
    def limited(self) -> bool:
        return self.act_on or bool(np.isfinite(self.rate).any())


def run_causal(p: CausalProblem, initial: np.ndarray, side: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """Every step of ``p`` from ``initial`` (n,) N (the forces before the first step) with the warm-start
    set ``side`` (n,) int8 or None. Returns (F (N, n) N, status (N,) object, backend (N,) object,
    certificate (N,), side after the last step, elapsed s)."""
    t0 = time.perf_counter()
    N, n = p.T.shape[0], p.w.size
    F = np.empty((N, n))
    res = np.empty(N)
    code = np.zeros(N, dtype=np.int8)
    status = np.empty(N, dtype=object)
    status.fill("optimal")
    backend = np.empty(N, dtype=object)
    backend.fill(DEFAULT_BACKEND)
    cert = np.empty(N)
    prev = np.array(initial, dtype=float)
    sd = np.zeros(n, dtype=np.int8) if side is None else np.array(side, dtype=np.int8)
    warm = side is not None
    work = np.empty(14 * n + 6)
    compiled = p.backend == DEFAULT_BACKEND
    k = 0
    slow: list[int] = []
    while k < N:
        if compiled:
            k = _run(p.G, p.T, p.dt, p.wt, p.l, p.u, p.rate, p.fml, p.tau_a, p.tau_d, p.act_on, p.rf, p.target,
                     p.accept, MAX_ITER, k, prev, sd, warm, F, res, code, work)
            if k >= N:
                break
        slow.append(k)
        F[k], status[k], backend[k], cert[k] = _engine_step(p, k, prev, sd)
        prev[:] = F[k]
        warm = True
        k += 1
    fast = np.ones(N, dtype=bool)
    fast[slow] = False
    cert[fast] = res[fast] / p.scale[fast]
    return F, status, backend, cert, sd, time.perf_counter() - t0


def _engine_step(p: CausalProblem, k: int, prev: np.ndarray, side: np.ndarray):
    """Step k by the engine's full lexicographic solve of the shifted problem (``side`` updated)."""
    n = p.w.size
    gk = 0 if p.G.shape[2] == 1 else k
    lo, hi, f0, Ts = np.empty(n), np.empty(n), np.empty(n), np.empty(3)
    _shift_one(p.G, gk, p.T[k], prev, float(p.dt[k]), p.l, p.u, p.rate, p.fml, p.tau_a, p.tau_d, p.act_on, p.rf,
               lo, hi, f0, Ts)
    Gk = p.G_rows[0 if p.G_rows.shape[0] == 1 else k][None]
    tol = Tolerances.from_strategy(p.tol)
    sol = solve_problem(BoundedQP(Gk, Ts[None], p.wt, lo, hi, p.a, tol), p.backend)
    D = sol.forces[0]
    F = np.minimum(np.maximum(f0 + D, f0 + lo), f0 + hi)
    side[:] = np.where(D <= lo + p.tol, -1, np.where(D >= hi - p.tol, 1, 0))
    return F, statuses(sol)[0], sol.backend[0], float(sol.certificate[0])
