"""The per-row diagnostics every strategy's result carries, in one compiled pass over the rows (numba).

For row k with G (3, n) mm (shared or the row's own), forces F (n,) N, torque T (3,) N·mm:

* produced torque p = G F and residual T − p (N·mm), its norm;
* tensions λᵢFᵢ (N);
* the null-space part (I − G⁺G) F (N) and its norm, the internal load: with one shared G the caller's
  projector P = I − G⁺G; with one G per row G⁺G F = Gᵀ(GGᵀ)⁻¹ G F with the 3×3 GGᵀ inverted by its
  adjugate where it is well conditioned (relative determinant above 1e-6: the adjugate then loses
  < 1e-13 relative) — the other rows are flagged for the caller's SVD pseudo-inverse;
* gross moment Σ‖gᵢ‖|Fᵢ| and co-contraction max(gross − ‖p‖, 0) (N·mm) with its index co/gross;
* the effort Σ wᵢFᵢ² (w in 1/N²);
* per muscle: active (F > tol), negative (F < −tol) and the bound code (indices into
  ``allocator._result.BOUND_CODES``: free 0, lower 1, upper 2, below_lower 3, above_upper 4; the
  last matching rule wins, in that order).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._compiled import INLINE, JIT, component_major, readonly

__all__ = ["row_diagnostics", "one_row", "Diagnostics", "OneRow"]


@njit(**INLINE)
def _row(G, gk, F, k, T, lam, w, lo, hi, tol, P, use_P, tension, produced, residual, rnorm, null, internal, co,
         co_idx, objective, bound, active, negative, ill):
    """Row k of every output from G[:, :, gk], F[k], T[k]: the null-space part by the projector P when
    ``use_P`` (one shared G), else by the adjugate of G Gᵀ (``ill[k]`` where it is ill-conditioned:
    null and internal then left for the caller)."""
    n = F.shape[1]
    px = py = pz = gross = obj = 0.0
    a = b = c = d = e = f = 0.0
    for i in range(n):
        x, y, z = G[0, i, gk], G[1, i, gk], G[2, i, gk]
        Fi = F[k, i]
        px += x * Fi
        py += y * Fi
        pz += z * Fi
        gross += math.sqrt(x * x + y * y + z * z) * abs(Fi)
        obj += w[i] * Fi * Fi
        tension[k, i] = lam[i] * Fi
        active[k, i] = Fi > tol
        negative[k, i] = Fi < -tol
        code = 2 if abs(Fi - hi[i]) <= tol else (1 if abs(Fi - lo[i]) <= tol else 0)
        if Fi < lo[i] - tol:
            code = 3
        if Fi > hi[i] + tol:
            code = 4
        bound[k, i] = code
        a += x * x
        b += x * y
        c += x * z
        d += y * y
        e += y * z
        f += z * z
    produced[k, 0], produced[k, 1], produced[k, 2] = px, py, pz
    rx, ry, rz = T[k, 0] - px, T[k, 1] - py, T[k, 2] - pz
    residual[k, 0], residual[k, 1], residual[k, 2] = rx, ry, rz
    rnorm[k] = math.sqrt(rx * rx + ry * ry + rz * rz)
    cc = max(gross - math.sqrt(px * px + py * py + pz * pz), 0.0)
    co[k] = cc
    co_idx[k] = cc / gross if gross > 0 else 0.0
    objective[k] = obj
    ill[k] = False
    s = 0.0
    if use_P:
        for i in range(n):
            v = 0.0
            for j in range(n):
                v += P[i, j] * F[k, j]
            null[k, i] = v
            s += v * v
        internal[k] = math.sqrt(s)
        return
    c00, c01, c02 = d * f - e * e, c * e - b * f, b * e - c * d
    c11, c12, c22 = a * f - c * c, b * c - a * e, a * d - b * b
    det = a * c00 + b * c01 + c * c02
    t3 = (a + d + f) / 3.0
    t3 = t3 if t3 > 0 else 1.0
    if not det > 1e-6 * t3 * t3 * t3:
        ill[k] = True
        return
    yx = (c00 * px + c01 * py + c02 * pz) / det
    yy = (c01 * px + c11 * py + c12 * pz) / det
    yz = (c02 * px + c12 * py + c22 * pz) / det
    for i in range(n):
        v = F[k, i] - (G[0, i, gk] * yx + G[1, i, gk] * yy + G[2, i, gk] * yz)
        null[k, i] = v
        s += v * v
    internal[k] = math.sqrt(s)


@njit(**JIT)
def _diagnostics(G, F, T, lam, w, lo, hi, tol, P, tension, produced, residual, rnorm, null, internal, co, co_idx,
                 objective, bound, active, negative, ill):
    shared = G.shape[2] == 1
    for k in range(F.shape[0]):
        _row(G, 0 if shared else k, F, k, T, lam, w, lo, hi, tol, P, shared, tension, produced, residual, rnorm,
             null, internal, co, co_idx, objective, bound, active, negative, ill)


class Diagnostics:
    """The arrays of :func:`row_diagnostics` (shapes (N, n), (N, 3) or (N,); units in the module doc)."""

    __slots__ = ("tensions", "produced", "residual", "residual_norm", "null", "internal", "co", "co_idx",
                 "objective", "bound", "active", "negative")

    def __init__(self, N: int, n: int):
        self.tensions, self.null = np.empty((N, n)), np.empty((N, n))
        self.produced, self.residual = np.empty((N, 3)), np.empty((N, 3))
        self.residual_norm, self.internal, self.co, self.co_idx, self.objective = (np.empty(N) for _ in range(5))
        self.bound = np.empty((N, n), dtype=np.int8)
        self.active, self.negative = np.empty((N, n), dtype=bool), np.empty((N, n), dtype=bool)


def one_row(G: np.ndarray, F: np.ndarray, T: np.ndarray, lam: np.ndarray, w: np.ndarray, lower: np.ndarray,
            upper: np.ndarray, tol: float) -> OneRow:
    """The same for one row (the one-request fast path), with its own G's closed-form projector:
    G (3, n, 1) component-major, F (1, n), T (1, 3), the rest (n,), all read-only float64
    (:func:`allocator._compiled.readonly`; no conversion here). Two output blocks, few arguments:
    a compiled call costs per argument and per array made."""
    n = F.shape[1]
    out = np.empty(2 * n + 12)
    flags = np.empty(3 * n, dtype=np.int8)
    _diagnostics_one(G, F, T, lam, w, lower, upper, tol, out, flags)
    row = OneRow(out, flags, n)
    if out[2 * n + 11]:  # ill-conditioned G Gᵀ: the SVD pseudo-inverse
        g = G[:, :, 0]
        row.null[:] = F[0] - np.linalg.pinv(g) @ row.produced
        out[2 * n + 7] = math.sqrt(float(row.null @ row.null))
    return row


class OneRow:
    """Views of :func:`one_row`'s blocks: per muscle ``tensions``, ``null`` (n,) N, ``bound`` codes,
    ``active``, ``negative`` (n,); per axis ``produced``, ``residual`` (3,) N·mm; and the scalars."""

    __slots__ = ("tensions", "null", "produced", "residual", "scalars", "bound", "active", "negative")

    def __init__(self, out: np.ndarray, flags: np.ndarray, n: int):
        self.tensions, self.null = out[:n], out[n:2 * n]
        self.produced, self.residual = out[2 * n:2 * n + 3], out[2 * n + 3:2 * n + 6]
        self.scalars = out[2 * n + 6:2 * n + 11]  # residual norm, internal load, co, co index, objective
        self.bound, self.active, self.negative = flags[:n], flags[n:2 * n].view(bool), flags[2 * n:].view(bool)


@njit(**JIT)
def _diagnostics_one(G, F, T, lam, w, lo, hi, tol, out, flags):
    n = F.shape[1]
    tension, null = out[0:n].reshape((1, n)), out[n:2 * n].reshape((1, n))
    produced, residual = out[2 * n:2 * n + 3].reshape((1, 3)), out[2 * n + 3:2 * n + 6].reshape((1, 3))
    rnorm, internal, co = out[2 * n + 6:2 * n + 7], out[2 * n + 7:2 * n + 8], out[2 * n + 8:2 * n + 9]
    co_idx, objective = out[2 * n + 9:2 * n + 10], out[2 * n + 10:2 * n + 11]
    bound = flags[0:n].reshape((1, n))
    active, negative = flags[n:2 * n].reshape((1, n)), flags[2 * n:3 * n].reshape((1, n))
    ill = out[2 * n + 11:2 * n + 12]  # 1.0 where G Gᵀ is ill-conditioned
    _row(G, 0, F, 0, T, lam, w, lo, hi, tol, G[0], False, tension, produced, residual, rnorm, null, internal, co,
         co_idx, objective, bound, active, negative, ill)


def row_diagnostics(G: np.ndarray, F: np.ndarray, T: np.ndarray, lam: np.ndarray, w: np.ndarray, lower: np.ndarray,
                    upper: np.ndarray, tol: float) -> Diagnostics:
    """Diagnostics of forces F (N, n) N for torques T (N, 3) N·mm with G (1 | N, 3, n) mm; λ, w, bounds
    (n,). Rows whose GGᵀ is ill-conditioned get the null-space part from the SVD pseudo-inverse."""
    Gc, F, T = component_major(G), readonly(F), readonly(T)
    N, n = F.shape
    out = Diagnostics(N, n)
    shared = G.shape[0] == 1
    # One null-space projector for every row of a shared G (its SVD pseudo-inverse).
    P = readonly(np.eye(n) - np.linalg.pinv(G[0]) @ G[0] if shared else np.empty((0, 0)))
    ill = np.empty(N, dtype=bool)
    _diagnostics(Gc, F, T, readonly(lam), readonly(w), readonly(lower), readonly(upper), float(tol), P, out.tensions,
                 out.produced, out.residual, out.residual_norm, out.null, out.internal, out.co, out.co_idx, out.objective,
                 out.bound, out.active, out.negative, ill)
    if not shared and ill.any():
        bad = np.flatnonzero(ill)
        out.null[bad] = F[bad] - np.einsum("Nki,Ni->Nk", np.linalg.pinv(G[bad]), out.produced[bad])
        out.internal[bad] = np.sqrt(np.einsum("Nk,Nk->N", out.null[bad], out.null[bad]))
    return out
