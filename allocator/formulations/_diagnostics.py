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

from .._compiled import JIT, component_major, readonly

__all__ = ["row_diagnostics", "Diagnostics"]


@njit(**JIT)
def _diagnostics(G, F, T, lam, w, lo, hi, tol, P, tension, produced, residual, rnorm, null, internal, co, co_idx,
                 objective, bound, active, negative, ill):
    shared = G.shape[2] == 1
    N, n = F.shape
    for k in range(N):
        gk = 0 if shared else k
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
            if not shared:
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
        s = 0.0
        if shared:
            for i in range(n):
                v = 0.0
                for j in range(n):
                    v += P[i, j] * F[k, j]
                null[k, i] = v
                s += v * v
            internal[k] = math.sqrt(s)
            ill[k] = False
            continue
        c00, c01, c02 = d * f - e * e, c * e - b * f, b * e - c * d
        c11, c12, c22 = a * f - c * c, b * c - a * e, a * d - b * b
        det = a * c00 + b * c01 + c * c02
        t3 = (a + d + f) / 3.0
        t3 = t3 if t3 > 0 else 1.0
        if not det > 1e-6 * t3 * t3 * t3:
            ill[k] = True
            continue
        ill[k] = False
        yx = (c00 * px + c01 * py + c02 * pz) / det
        yy = (c01 * px + c11 * py + c12 * pz) / det
        yz = (c02 * px + c12 * py + c22 * pz) / det
        for i in range(n):
            v = F[k, i] - (G[0, i, gk] * yx + G[1, i, gk] * yy + G[2, i, gk] * yz)
            null[k, i] = v
            s += v * v
        internal[k] = math.sqrt(s)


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
