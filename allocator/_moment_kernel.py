"""G(gaze) for many rotations in one compiled pass (numba): the moment formulas of :mod:`._geometry`.

For rotation R (3×3) and muscle i with insertion I₀ᵢ, pulley Pᵢ and wrap radius rᵢ (mm): I = R I₀ᵢ,
c = I × Pᵢ; the muscle wraps when I·Pᵢ < rᵢ², and its λ-scaled moment column is
λᵢ rᵢ c/|c| (wrapping) or λᵢ c/|Pᵢ − I| (not wrapping); 0 when c = 0. Written component-major,
(3, n, N) C-contiguous, the layout of :meth:`allocator.EyeModel.moment_matrix`'s (N, 3, n) view.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._compiled import JIT, readonly

__all__ = ["moment_matrix_cmajor"]


@njit(**JIT)
def _moments(R, I, P, r, lam, out, wraps):
    N, n = R.shape[0], I.shape[0]
    for k in range(N):
        r00, r01, r02 = R[k, 0, 0], R[k, 0, 1], R[k, 0, 2]
        r10, r11, r12 = R[k, 1, 0], R[k, 1, 1], R[k, 1, 2]
        r20, r21, r22 = R[k, 2, 0], R[k, 2, 1], R[k, 2, 2]
        for i in range(n):
            ix, iy, iz = I[i, 0], I[i, 1], I[i, 2]
            px, py, pz = P[i, 0], P[i, 1], P[i, 2]
            x = r00 * ix + r01 * iy + r02 * iz
            y = r10 * ix + r11 * iy + r12 * iz
            z = r20 * ix + r21 * iy + r22 * iz
            cx, cy, cz = y * pz - z * py, z * px - x * pz, x * py - y * px
            cn = math.sqrt(cx * cx + cy * cy + cz * cz)
            wr = x * px + y * py + z * pz < r[i] * r[i]
            if cn <= 0.0:
                f = 0.0
            elif wr:
                f = r[i] / cn
            else:
                pl = math.sqrt((px - x) ** 2 + (py - y) ** 2 + (pz - z) ** 2)
                f = 1.0 / pl if pl > 0 else 1.0
            f *= lam[i]
            out[0, i, k] = cx * f
            out[1, i, k] = cy * f
            out[2, i, k] = cz * f
            wraps[k, i] = wr


def moment_matrix_cmajor(R: np.ndarray, I: np.ndarray, P: np.ndarray, r: np.ndarray,
                         lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """R (N, 3, 3) rotations; I (n, 3) insertions at rest and P (n, 3) pulleys, mm; r (n,) wrap radii,
    mm; λ (n,). Returns G as (3, n, N) mm and the wrap flags (N, n)."""
    N, n = R.shape[0], I.shape[0]
    out = np.empty((3, n, N))
    wraps = np.empty((N, n), dtype=bool)
    _moments(readonly(R), readonly(I), readonly(P), readonly(r), readonly(lam), out, wraps)
    return out, wraps
