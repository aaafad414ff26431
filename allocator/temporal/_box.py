"""The per-step box of a sequence and which limit defines each of its faces (compiled, numba).

For step t with the previous forces Fₜ₋₁ (N, LR-equivalent) and the time step dt (s)::

    loᵢ = max(lᵢ, Fᵢ,ₜ₋₁ − rᵢ dt, act_lowᵢ)        hiᵢ = min(uᵢ, Fᵢ,ₜ₋₁ + rᵢ dt, act_highᵢ)

with the activation bounds of first-order activation dynamics ȧ = (e − a)/τ, e ∈ [0, 1], integrated
exactly over dt from a = λᵢFᵢ,ₜ₋₁/F_max,ᵢ (the activation of the force, as in :mod:`allocator.dynamics`:
the tension λF over the muscle's maximum force)::

    a ∈ [a e^(−dt/τ_deact), 1 − (1 − a) e^(−dt/τ_act)]   →   F ∈ [Fₜ₋₁ α_d, F_max/λ − (F_max/λ − Fₜ₋₁) α_a]

(α = e^(−dt/τ); e = 0 and e = 1 are the fastest decay and rise). The box always contains Fₜ₋₁ when
Fₜ₋₁ is admissible (l ≤ F ≤ u, F ≤ F_max/λ with activation dynamics), so it is never empty.

Limit codes per muscle and step (:data:`LIMIT_CODES`): the face the force sits on (within the
strategy's ``tolerance``) and the limit that defines it; a static bound wins a tie (a muscle resting
at 0 N is at its ``lower`` bound, not at a rate limit that happens to coincide).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._compiled import INLINE, JIT

__all__ = ["LIMIT_CODES", "LIMITS", "step_box", "limit_codes"]

#: Code → label of what bounds a muscle at a step ("" = nothing: the force is inside its box).
LIMIT_CODES = ("", "lower", "upper", "rate", "activation")
#: The limit labels (the per-muscle flags of a result).
LIMITS = LIMIT_CODES[1:]
NONE, LOWER, UPPER, RATE, ACTIVATION = range(5)


@njit(**INLINE)
def box_face(i, prev, dt, l, u, rate, fml, aa, ad, act_on):
    """(lo, hi, lo code, hi code) of muscle i; ``rate`` inf = no rate limit; aa = e^(−dt/τ_act),
    ad = e^(−dt/τ_deact) (computed once per step by :func:`alphas`)."""
    lo, lo_c = l[i], LOWER
    hi, hi_c = u[i], UPPER
    p = prev[i]
    r = rate[i] * dt
    if p - r > lo:
        lo, lo_c = p - r, RATE
    if p + r < hi:
        hi, hi_c = p + r, RATE
    if act_on:
        a = min(max(p, 0.0), fml[i])
        al = a * ad
        ah = fml[i] - (fml[i] - a) * aa
        if al > lo:
            lo, lo_c = al, ACTIVATION
        if ah < hi:
            hi, hi_c = ah, ACTIVATION
    return lo, hi, lo_c, hi_c


@njit(**INLINE)
def alphas(dt, tau_a, tau_d):
    """(e^(−dt/τ_act), e^(−dt/τ_deact)): the activation decay over one step (τ in s)."""
    return math.exp(-dt / tau_a), math.exp(-dt / tau_d)


@njit(**INLINE)
def face_code(f, lo, hi, lc, hc, li, ui, tol):
    """The limit code of force f in its box: the face it sits on within ``tol``, a static bound
    winning a tie with a temporal one at the same value."""
    if f <= lo + tol:
        return LOWER if f <= li + tol else lc
    if f >= hi - tol:
        return UPPER if f >= ui - tol else hc
    return NONE


@njit(**JIT)
def _box_all(prev, dt, l, u, rate, fml, tau_a, tau_d, act_on, lo, hi):
    aa, ad = alphas(dt, tau_a, tau_d)
    for i in range(l.size):
        lo[i], hi[i], _, _ = box_face(i, prev, dt, l, u, rate, fml, aa, ad, act_on)


def step_box(prev: np.ndarray, dt: float, l: np.ndarray, u: np.ndarray, rate: np.ndarray, fml: np.ndarray,
             tau_s: tuple[float, float] | None) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) (n,) N of one step: previous forces ``prev`` (n,) N, ``dt`` s, bounds l, u (n,) N, rate
    r (n,) N/s (inf = none), F_max/λ ``fml`` (n,) N, ``tau_s`` (τ_act, τ_deact) s or None."""
    n = l.size
    lo, hi = np.empty(n), np.empty(n)
    ta, td = tau_s if tau_s is not None else (1.0, 1.0)
    _box_all(np.ascontiguousarray(prev, dtype=float), float(dt), l, u, rate, fml, float(ta), float(td),
             tau_s is not None, lo, hi)
    return lo, hi


@njit(**JIT)
def _codes(F, F0, dt, l, u, rate, fml, tau_a, tau_d, act_on, tol, out, prev):
    N, n = F.shape
    for i in range(n):
        prev[i] = F0[i]
    for k in range(N):
        aa, ad = alphas(dt[k], tau_a, tau_d)
        for i in range(n):
            lo, hi, lc, hc = box_face(i, prev, dt[k], l, u, rate, fml, aa, ad, act_on)
            out[k, i] = face_code(F[k, i], lo, hi, lc, hc, l[i], u[i], tol)
        for i in range(n):
            prev[i] = F[k, i]


def limit_codes(F: np.ndarray, F0: np.ndarray, dt: np.ndarray, l: np.ndarray, u: np.ndarray, rate: np.ndarray,
                fml: np.ndarray, tau_s: tuple[float, float] | None, tol: float) -> np.ndarray:
    """(N, n) int8 :data:`LIMIT_CODES` of forces F (N, n) N starting from F0 (n,) N with steps dt (N,) s
    (dt[0] from F0 to F[0]); the boxes are rebuilt from the answer itself, so the codes say which limit
    binds whichever horizon computed F."""
    out = np.empty(F.shape, dtype=np.int8)
    ta, td = tau_s if tau_s is not None else (1.0, 1.0)
    _codes(np.ascontiguousarray(F, dtype=float), np.ascontiguousarray(F0, dtype=float),
           np.ascontiguousarray(dt, dtype=float), l, u, rate, fml, float(ta), float(td), tau_s is not None,
           float(tol), out, np.empty(F.shape[1]))
    return out
