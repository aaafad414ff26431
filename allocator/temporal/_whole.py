"""The whole horizon: one sparse banded QP over every step (offline, zero lag), by Clarabel or OSQP
through qpsolvers.

Variables x = (F₀, …, F_{N−1}) (N·n, N), with F₋₁ = the initial forces (fixed)::

    minimise   Σₜ ½ Fₜᵀ W Fₜ + ½ ρ (Fₜ − Fₜ₋₁)ᵀ W (Fₜ − Fₜ₋₁)
    subject to Gₜ Fₜ = Tₜ                                       (3N equalities)
               l ≤ Fₜ ≤ u                                        (bounds)
               −r dtₜ ≤ Fₜ − Fₜ₋₁ ≤ r dtₜ                         (rate, 2 per muscle and step)
               α_d Fₜ₋₁ ≤ Fₜ ≤ F_max/λ (1 − α_a) + α_a Fₜ₋₁        (activation, α = e^(−dt/τ))

P is block tridiagonal (diagonal blocks (1 + 2ρ)W, (1 + ρ)W for the last; off-diagonal −ρW), every
constraint couples two consecutive steps: the KKT matrix is banded and the interior-point solve is
linear in N. The activation rows are the exact discretisation of :mod:`._box` (linear because
0 ≤ F ≤ F_max/λ on every step, which the bounds themselves keep).

When the equalities cannot all hold with the limits, the answer is lexicographic as each step's:
phase 1 minimises Σₜ ½ eₜᵀ A eₜ (A the axis weights) with eₜ = Gₜ Fₜ − Tₜ over the same constraints
(its torques τ* = T + e* are unique), phase 2 is the problem above with Gₜ Fₜ = τ*ₜ.

Size limit: :data:`WHOLE_MAX_STEPS` steps (memory of the sparse factorisation grows linearly, about
10 kB per step for six muscles with every limit on).
"""

from __future__ import annotations

import math
import time
import warnings
from typing import TYPE_CHECKING

import numpy as np

from .._errors import OptionError
from ..formulations._qp_backends import available_backends

if TYPE_CHECKING:  # scipy.sparse where the QP is built: 0.2–0.5 s a service worker's start need not pay
    import scipy.sparse as sp

__all__ = ["solve_whole", "WHOLE_BACKENDS", "WHOLE_MAX_STEPS"]

#: Solvers of the whole-horizon QP (through qpsolvers), default first.
WHOLE_BACKENDS = ("clarabel", "osqp")
#: Largest number of steps accepted for the whole horizon.
WHOLE_MAX_STEPS = 200_000
#: Interior-point tolerances: tighter ones cost 4× the iterations' time (measured, 2 000 steps with every limit)
#: for digits below the forces' own 1e-6 N agreement with an independent solve.
_CLARABEL = dict(tol_gap_abs=1e-9, tol_gap_rel=1e-9, tol_feas=1e-9, max_iter=200)
_OSQP = dict(eps_abs=1e-10, eps_rel=1e-10, max_iter=200_000, polish=True, verbose=False)
#: Phase 1 (the least residual of unattainable sequences): its torques τ* carry the square root of the
#: objective's gap, so the gap is closed to round-off.
PHASE1 = {"clarabel": dict(_CLARABEL, tol_gap_abs=1e-14, tol_gap_rel=1e-14, tol_feas=1e-12, tol_ktratio=1e-10,
                           max_iter=80),
          "osqp": _OSQP}


def _blocks(N: int, n: int, diag: np.ndarray, off: np.ndarray | None) -> sp.csc_matrix:
    """Sparse (N·n, N·n) with diagonal entries ``diag`` (N·n,) and sub/super-diagonal blocks ``off``
    (N − 1)·n (each muscle couples only to itself at the neighbouring step)."""
    import scipy.sparse as sp

    if off is None or N < 2:
        return sp.diags(diag, format="csc")
    return sp.diags([off, diag, off], [-n, 0, n], format="csc")


def _pair(N: int, n: int, a: np.ndarray, b: np.ndarray) -> sp.csr_matrix:
    """Rows k·n + i for k ≥ 1: aₖᵢ Fₖ,ᵢ + bₖᵢ Fₖ₋₁,ᵢ (a, b (N − 1, n)); (N − 1)·n rows."""
    import scipy.sparse as sp

    m = (N - 1) * n
    rows = np.arange(m)
    cols = np.arange(n, N * n)
    return sp.csr_matrix((np.concatenate([a.ravel(), b.ravel()]), (np.concatenate([rows, rows]),
                                                                   np.concatenate([cols, cols - n]))),
                         shape=(m, N * n))


def solve_whole(G: np.ndarray, T: np.ndarray, dt: np.ndarray, w: np.ndarray, l: np.ndarray, u: np.ndarray,
                a: np.ndarray, tol: float, rho: float, rate: np.ndarray, fml: np.ndarray,
                tau_s: tuple[float, float] | None, initial: np.ndarray, backend: str = "clarabel"
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """The whole-horizon answer: (F (N, n) N, status (N,) object, backend (N,) object, certificate (N,)
    NaN (not certified per step), elapsed s). G (N|1, 3, n) mm, T (N, 3) N·mm, dt (N,) s (dt[0] from
    ``initial``), w, l, u, rate, fml (n,), a (3,), (τ_act, τ_deact) s or None."""
    import scipy.sparse as sp

    from qpsolvers import Problem, solve_problem

    if backend not in WHOLE_BACKENDS:
        raise OptionError("backend", f"unknown whole-horizon solver {backend!r}", choices=WHOLE_BACKENDS)
    if backend not in available_backends():
        raise OptionError("backend", f"solver {backend!r} is not installed here",
                          choices=[b for b in WHOLE_BACKENDS if b in available_backends()])
    t0 = time.perf_counter()
    N, n = T.shape[0], w.size
    if N > WHOLE_MAX_STEPS:
        raise OptionError("torques", f"the whole horizon takes at most {WHOLE_MAX_STEPS} steps, got {N}; "
                                     "use horizon='causal' or split the sequence")
    Gb = np.broadcast_to(G, (N, 3, n))
    wN = np.tile(w, N)
    diag = (1.0 + rho) * wN
    if N > 1:
        diag[: (N - 1) * n] += rho * wN[: (N - 1) * n]
    P = _blocks(N, n, diag, -rho * wN[: (N - 1) * n] if rho > 0 else None)
    q = np.zeros(N * n)
    q[:n] = -rho * w * initial
    rows = np.repeat(np.arange(3 * N), n)
    cols = (np.arange(N)[:, None, None] * n + np.arange(n)[None, None, :]).repeat(3, axis=1).ravel()
    A = sp.csc_matrix((Gb.ravel(), (rows, cols)), shape=(3 * N, N * n))
    b = T.ravel().astype(float)
    lb, ub = np.tile(l, N).astype(float), np.tile(u, N).astype(float)
    # the first step's limits are against the fixed initial forces: plain bounds
    r0 = rate * dt[0]
    lb[:n] = np.maximum(lb[:n], initial - r0)
    ub[:n] = np.minimum(ub[:n], initial + r0)
    blocks, h = [], []
    if N > 1:
        rdt = rate[None, :] * dt[1:, None]  # (N − 1, n)
        fin = np.isfinite(rdt)
        if fin.any():
            one = np.ones((N - 1, n))
            Rp = _pair(N, n, one, -one)
            keep = np.flatnonzero(fin.ravel())
            blocks += [Rp[keep], -Rp[keep]]
            h += [rdt.ravel()[keep], rdt.ravel()[keep]]
    if tau_s is not None:
        aa = np.exp(-dt[:, None] / tau_s[0]) * np.ones((1, n))
        ad = np.exp(-dt[:, None] / tau_s[1]) * np.ones((1, n))
        a0 = np.minimum(np.maximum(initial, 0.0), fml)
        lb[:n] = np.maximum(lb[:n], a0 * ad[0])
        ub[:n] = np.minimum(ub[:n], fml - (fml - a0) * aa[0])
        if N > 1:
            one = np.ones((N - 1, n))
            blocks += [_pair(N, n, -one, ad[1:]), _pair(N, n, one, -aa[1:])]
            h += [np.zeros((N - 1) * n), (fml[None, :] * (1.0 - aa[1:])).ravel()]
    Gin = sp.vstack(blocks, format="csc") if blocks else None
    hin = np.concatenate(h) if h else None
    opts = _CLARABEL if backend == "clarabel" else _OSQP

    def run(P_, q_, A_, b_, lb_, ub_, G_=Gin, h_=hin, o=opts):
        with warnings.catch_warnings():
            # an infeasible phase 2 is expected (the torques are then unattainable): phase 1 follows
            warnings.simplefilter("ignore", UserWarning)
            sol = solve_problem(Problem(P_, q_, G_, h_, A_, b_, lb_, ub_), solver=backend, **o)
        return sol if sol.found and sol.x is not None and np.all(np.isfinite(sol.x)) else None

    sol = run(P, q, A, b, lb, ub)
    unattainable = np.zeros(N, dtype=bool)
    if sol is None:
        # phase 1: the least weighted torque error over the same constraints, then the effort at τ*
        E = sp.identity(3 * N, format="csc")
        P1 = sp.block_diag([sp.csc_matrix((N * n, N * n)), sp.diags(np.tile(a, N))], format="csc")
        A1 = sp.hstack([A, -E], format="csc")
        G1 = None if Gin is None else sp.hstack([Gin, sp.csc_matrix((Gin.shape[0], 3 * N))], format="csc")
        big = np.full(3 * N, np.inf)
        # τ* = T + e* is unique but only as accurate as the square root of phase 1's objective gap
        # (|Δe|² ≈ 2 Δobjective): phase 1 takes the tighter tolerances of PHASE1
        args1 = (P1, np.zeros(N * n + 3 * N), A1, b, np.concatenate([lb, -big]), np.concatenate([ub, big]), G1, hin)
        s1 = run(*args1, PHASE1[backend])
        if s1 is None:  # the tight gap not reached (long sequences): the ordinary tolerances
            s1 = run(*args1)
        if s1 is None:
            raise RuntimeError(f"whole horizon: {backend} found no solution of the least-residual phase")
        F1 = s1.x[: N * n]
        tau = A @ F1
        e = (tau - b).reshape(N, 3)
        unattainable = np.linalg.norm(e, axis=1) > tol * (1.0 + np.linalg.norm(T, axis=1))
        sol = run(P, q, A, tau, lb, ub)
        x = F1 if sol is None else sol.x
    else:
        x = sol.x
    F = np.minimum(np.maximum(x.reshape(N, n), l), u)  # the solver's bound slack (≤ its tolerance) only
    status = np.where(unattainable, "unattainable", "optimal").astype(object)
    be = np.empty(N, dtype=object)
    be.fill(f"whole:{backend}")
    return F, status, be, np.full(N, math.nan), time.perf_counter() - t0
