"""Muscle paths over OpenSim ``WrapSphere`` objects, vectorised over gazes (wrap mode ``opensim_sphere``).

OpenSim semantics (``WrapSphere::wrapLine``, OpenSim 3.x/4.x, quadrant ``all``), per muscle with a sphere of
radius ``r`` whose centre ``c₀`` (mm, globe frame in primary position) turns with the globe, ``C = R c₀``:

* the path is origin ``O`` → pulley ``P`` (both fixed in the head) → insertion ``I = R I₀`` on the globe,
  and only the segment ``P → I`` may wrap;
* it wraps when neither end lies inside the sphere (``|P − C| ≥ r`` and ``|I − C| ≥ r``; OpenSim returns
  *insideRadius* otherwise and keeps the straight line) and the straight segment ``P → I`` enters the sphere
  (its closest point to ``C`` lies strictly between the ends, at distance < r);
* wrapping, the path runs ``P`` → tangent point ``T₁`` → great-circle arc in the plane through ``C``, ``P``
  and ``I`` → tangent point ``T₂`` → ``I``: the insertion may lie off the sphere (UPAT's lie up to 1 mm out).

Length ``L = |P − O| + |T₁ − P| + r·∠(T₁ − C, T₂ − C) + |I − T₂|`` (mm; without a wrap
``|P − O| + |I − P|``). Everything past ``T₁`` moves with the globe, so ``−dL/dθ`` about a unit axis ``a``
is ``a · (T₁ × u)`` with ``u = (P − T₁)/|P − T₁|``: the moment of a unit pull about the globe centre is
``m = T₁ × u`` (``I × u`` with ``u`` towards ``P`` when not wrapping), in mm — what OpenSim's
``computeMomentArm`` returns (in metres) for a coordinate whose angular-velocity axis is ``a``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["OpenSimSpherePaths", "opensim_sphere_paths"]


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


class OpenSimSpherePaths:
    """Per-gaze, per-muscle path quantities, the interface of :class:`allocator._geometry.MusclePaths`.

    Arrays (N, n) or (N, n, 3), mm: ``insertion``, ``tangent`` (where the pull acts on the globe: ``T₁``
    when wrapping, else the insertion), ``direction`` (unit pull there, towards the pulley), ``moment``
    (moment of a 1 N pull about the globe centre, mm), ``wraps`` (bool), ``length``, ``arc``.
    """

    def __init__(self, rotations: np.ndarray, origin: np.ndarray, insertion: np.ndarray, pulley: np.ndarray,
                 centre: np.ndarray, radius: np.ndarray):
        R = np.asarray(rotations, dtype=float)
        self._r = r = np.asarray(radius, dtype=float)[None, :]
        self._O, self._P = O, P = np.asarray(origin, dtype=float), np.asarray(pulley, dtype=float)
        ins = np.matmul(R[:, None], np.asarray(insertion, dtype=float)[None, :, :, None])[..., 0]
        c0 = np.asarray(centre, dtype=float)
        C = np.matmul(R[:, None], c0[None, :, :, None])[..., 0] if np.any(c0) else np.zeros_like(ins)
        p = P[None] - C  # pulley and insertion relative to the sphere's centre
        i = ins - C
        pn2, in2 = (p * p).sum(-1), (i * i).sum(-1)
        seg = i - p
        seg2 = (seg * seg).sum(-1)
        # Closest point of P + t (I − P) to the centre: t* = −p·seg/|seg|²; it must lie inside (0, 1).
        t_star = -(p * seg).sum(-1) / np.where(seg2 > 0, seg2, 1.0)
        closest = p + t_star[..., None] * seg
        d2 = (closest * closest).sum(-1)
        r2 = r * r
        wraps = (pn2 >= r2) & (in2 >= r2) & (t_star > 0) & (t_star < 1) & (d2 < r2)
        t1 = self._tangent(p, pn2, i)  # from the pulley towards the insertion
        point = np.where(wraps[..., None], t1 + C, ins)
        d = P[None] - point
        direction = d / np.sqrt((d * d).sum(-1))[..., None]
        self._p, self._i, self._in2, self._t1, self._seg2 = p, i, in2, t1, seg2
        self.insertion = ins
        self.tangent = point
        self.direction = direction
        self.moment = np.cross(point, direction)
        self.wraps = wraps
        self._len: tuple[np.ndarray, np.ndarray] | None = None

    def _tangent(self, a: np.ndarray, an2: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Tangent point from ``a`` (relative to the centre) in the plane of ``a`` and ``b``, on b's side."""
        r = self._r
        perp = _unit(b - ((b * a).sum(-1) / an2)[..., None] * a)
        along = np.sqrt(np.maximum(an2 - r * r, 0.0))
        return (r * r / an2)[..., None] * a + (r * along / np.sqrt(an2))[..., None] * perp

    def _lengths(self) -> tuple[np.ndarray, np.ndarray]:
        if self._len is None:
            p, i, t1, r = self._p, self._i, self._t1, self._r
            t2 = self._tangent(i, self._in2, p)  # from the insertion towards the pulley
            cosang = np.clip((_unit(t1) * _unit(t2)).sum(-1), -1.0, 1.0)
            arc = np.where(self.wraps, r * np.arccos(cosang), 0.0)
            wrapped = np.linalg.norm(p - t1, axis=-1) + arc + np.linalg.norm(i - t2, axis=-1)
            length = np.linalg.norm(self._P - self._O, axis=-1)[None, :] + np.where(self.wraps, wrapped,
                                                                                  np.sqrt(self._seg2))
            self._len = (length, arc)
        return self._len

    @property
    def length(self) -> np.ndarray:
        return self._lengths()[0]

    @property
    def arc(self) -> np.ndarray:
        return self._lengths()[1]

    def moment_matrix(self, lam: np.ndarray) -> np.ndarray:
        """G = (moment ⊙ λ) as (N, 3, n), mm·λ (``G @ F`` in N·mm for LR-equivalent forces F in N)."""
        return np.ascontiguousarray(np.swapaxes(self.moment * np.asarray(lam)[None, :, None], 1, 2))


def opensim_sphere_paths(rotations: np.ndarray, origin: np.ndarray, insertion: np.ndarray, pulley: np.ndarray,
                         centre: np.ndarray, radius: np.ndarray) -> OpenSimSpherePaths:
    """Paths for rotations (N, 3, 3), points (n, 3) mm, sphere centres (n, 3) mm (globe frame, primary
    position) and radii (n,) mm."""
    return OpenSimSpherePaths(rotations, origin, insertion, pulley, centre, radius)
