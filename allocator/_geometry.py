"""Muscle paths and moment arms about the globe centre, vectorised over gazes.

Geometry (Kim, Imran & Yi 2020, assumption 4; SEE++): the insertion ``I = R I₀`` turns with the globe,
origin ``O`` and pulley ``P`` stay fixed in the head. Each muscle wraps a sphere of radius ``r`` about
the centre — by default its own virtual globe through its insertion (``r = |I₀|``, SEE++), or the globe
itself (``r`` = globe radius, insertions projected radially onto it). The tangent point ``T`` lies in the
plane through the centre, ``I`` and ``P``, with ``|T| = r`` and ``T·P = r²``.

* Wrapping (the straight line ``I → P`` enters the sphere, i.e. ``I·P < r²``): the force acts at ``T``
  along ``P − T``; its moment about the centre is ``r · (I × P)/|I × P|`` (lever arm ``r``).
* Not wrapping: the force acts at ``I`` along ``P − I``; moment ``(I × P)/|P − I|``.

Both agree at the transition ``I·P = r²``. Lengths in mm, moments of a unit (1 N) pull in N·mm/N = mm.
"""

from __future__ import annotations

import numpy as np

__all__ = ["MusclePaths", "muscle_paths"]


class MusclePaths:
    """Per-gaze, per-muscle path quantities; arrays have shape (N, n) or (N, n, 3).

    Attributes: ``insertion`` (rotated insertion on its wrap sphere, mm), ``tangent`` (point where the
    force acts, mm: the tangent point when wrapping, else the insertion), ``direction`` (unit pull
    direction at that point), ``moment`` (moment of a unit pull, mm), ``wraps`` (bool), ``length``
    (origin → pulley → tangent point → arc → insertion, mm), ``arc`` (wrapped arc length, mm).

    Computed on first access: G(gaze) (``moment``, ``moment_matrix``, ``wraps``) by the one compiled
    kernel (:mod:`._moment_kernel`), the other path quantities in numpy on demand.
    """

    def __init__(self, rotations: np.ndarray, origin: np.ndarray, insertion: np.ndarray, pulley: np.ndarray,
                 wrap_radius: np.ndarray):
        self._R, self._O, self._I, self._P, self._r = rotations, origin, insertion, pulley, wrap_radius
        self._cache: dict[str, np.ndarray] = {}

    # -- path intermediates (numpy, on demand) for the quantities other than G
    def _core(self) -> dict[str, np.ndarray]:
        c = self._cache
        if "ins3" not in c:
            c.update(_path_core(self._R, self._I, self._P, self._r))
        return c

    def _moment(self) -> tuple[np.ndarray, np.ndarray]:
        """Unit-pull moments (N, 3, n) (a view of a (3, n, N) block) and the wrap flags (N, n): the one
        compiled G(gaze), with λ = 1."""
        c = self._cache
        if "moment" not in c:
            out, wraps = _moment_matrix_cmajor(self._R, self._I, self._P, self._r, np.ones(self._I.shape[0]))
            c["moment"] = out.transpose(2, 0, 1)
            c.setdefault("wraps", wraps)
        return c["moment"], c["wraps"]

    @property
    def moment(self) -> np.ndarray:
        return np.swapaxes(self._moment()[0], 1, 2)

    def moment_matrix(self, lam: np.ndarray) -> np.ndarray:
        """G = moment ⊙ λ (mm·λ, so G F is in N·mm), shape (N, 3, n): always the one compiled
        G(gaze) (:mod:`._moment_kernel`), whatever else was computed before.

        Stored component-major: the array is a transposed view of a C-contiguous (3, n, N) block
        (``G.transpose(1, 2, 0)`` is contiguous again), the layout in which the engine and the
        diagnostics run every operation as one long contiguous pass."""
        out, wraps = _moment_matrix_cmajor(self._R, self._I, self._P, self._r, lam)
        self._cache.setdefault("wraps", wraps)
        return out.transpose(2, 0, 1)

    @property
    def wraps(self) -> np.ndarray:
        return self._moment()[1]

    @property
    def insertion(self) -> np.ndarray:
        return np.swapaxes(self._core()["ins3"], 1, 2)

    def _rest(self) -> dict[str, np.ndarray]:
        c = self._core()
        if "tangent" not in c:
            ins = self.insertion
            P, r = self._P, self._r[None, :]
            p = np.broadcast_to(P, ins.shape)
            r2 = r * r
            ip, wraps = c["ip"], c["wraps"]
            pn2 = np.einsum("ni,ni->n", P, P)[None, :]
            pn = np.sqrt(pn2)
            # In-plane unit vector perpendicular to P, pointing towards I.
            q = ins - (ip / pn2)[..., None] * p
            qn = np.linalg.norm(q, axis=-1, keepdims=True)
            qhat = q / np.where(qn > 0, qn, 1.0)
            free_len = np.sqrt(np.maximum(pn2 - r2, 0.0))  # |P − T|
            tan = (r2 / pn2)[..., None] * p + (r * free_len / pn)[..., None] * qhat
            arc_angle = np.arctan2(np.linalg.norm(np.cross(tan, ins), axis=-1), np.einsum("Nni,Nni->Nn", tan, ins))
            arc = np.where(wraps, r * arc_angle, 0.0)
            point = np.where(wraps[..., None], tan, ins)
            d = p - point
            direction = d / np.linalg.norm(d, axis=-1, keepdims=True)
            o_p = np.linalg.norm(P - self._O, axis=-1)[None, :]
            length = o_p + np.where(wraps, free_len + arc, c["pi_len"])
            c.update(tangent=point, direction=direction, length=length, arc=arc)
        return c

    @property
    def tangent(self) -> np.ndarray:
        return self._rest()["tangent"]

    @property
    def direction(self) -> np.ndarray:
        return self._rest()["direction"]

    @property
    def length(self) -> np.ndarray:
        return self._rest()["length"]

    @property
    def arc(self) -> np.ndarray:
        return self._rest()["arc"]


def _path_core(R: np.ndarray, I: np.ndarray, P: np.ndarray, r: np.ndarray) -> dict[str, np.ndarray]:
    """The path intermediates for rotations R (N, 3, 3): rotated insertions ``ins3`` (N, 3, n), I·P
    ``ip``, |P − I| ``pi_len`` (N, n) and the wrap flags (I·P < r², the same test as the compiled
    G(gaze)). The moments themselves are :func:`_moment_matrix_cmajor`'s."""
    # R I₀ for every gaze and muscle, (N, 3, n): three broadcast multiply-adds. (Not a BLAS product:
    # a multi-threaded BLAS on these skinny shapes is several times slower on a busy machine.)
    ins3 = R[:, :, 0:1] * I[:, 0]
    ins3 += R[:, :, 1:2] * I[:, 1]
    ins3 += R[:, :, 2:3] * I[:, 2]
    X, Y, Z = ins3[:, 0], ins3[:, 1], ins3[:, 2]
    Px, Py, Pz = P[:, 0], P[:, 1], P[:, 2]
    ip = X * Px + Y * Py + Z * Pz
    pi_len = np.sqrt((Px - X) ** 2 + (Py - Y) ** 2 + (Pz - Z) ** 2)
    return {"ins3": ins3, "ip": ip, "pi_len": pi_len, "wraps": ip < r * r}


def _moment_matrix_cmajor(R: np.ndarray, I: np.ndarray, P: np.ndarray, r: np.ndarray,
                          lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """λ-scaled moments of unit pulls for rotations R (N, 3, 3) as a C-contiguous (3, n, N) array,
    and the wrap flags (N, n): the module's moment rule, one compiled pass over the gazes
    (:func:`._moment_kernel.moment_matrix_cmajor`, the one production G(gaze); its numpy reference
    is in the tests)."""
    from ._moment_kernel import moment_matrix_cmajor

    return moment_matrix_cmajor(R, I, P, r, lam)


def muscle_paths(
    rotations: np.ndarray,
    origin: np.ndarray,
    insertion: np.ndarray,
    pulley: np.ndarray,
    wrap_radius: np.ndarray,
) -> MusclePaths:
    """Paths for rotations (N, 3, 3) and muscles given by (n, 3) points and (n,) radii (computed lazily).

    ``insertion`` must already lie on its wrap sphere (``|insertion_i| = wrap_radius_i``).
    """
    return MusclePaths(np.asarray(rotations, dtype=float), np.asarray(origin, dtype=float),
                       np.asarray(insertion, dtype=float), np.asarray(pulley, dtype=float),
                       np.asarray(wrap_radius, dtype=float))
