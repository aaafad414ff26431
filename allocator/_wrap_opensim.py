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
        r = np.asarray(radius, dtype=float)[None, :]
        O, P = np.asarray(origin, dtype=float), np.asarray(pulley, dtype=float)
        ins = np.einsum("Nij,nj->Nni", R, np.asarray(insertion, dtype=float))
        C = np.einsum("Nij,nj->Nni", R, np.asarray(centre, dtype=float))
        p = P[None] - C  # pulley and insertion relative to the sphere's centre
        i = ins - C
        pn, i_n = np.linalg.norm(p, axis=-1), np.linalg.norm(i, axis=-1)
        seg = i - p
        seg2 = np.einsum("Nni,Nni->Nn", seg, seg)
        # Closest point of P + t (I − P) to the centre: t* = −p·seg/|seg|²; it must lie inside (0, 1).
        t_star = -np.einsum("Nni,Nni->Nn", p, seg) / np.where(seg2 > 0, seg2, 1.0)
        closest = p + t_star[..., None] * seg
        d2 = np.einsum("Nni,Nni->Nn", closest, closest)
        wraps = (pn >= r) & (i_n >= r) & (t_star > 0) & (t_star < 1) & (d2 < r * r)
        # Tangent points in the plane of p and i: from p towards i, and from i towards p.
        def tangent(a: np.ndarray, an: np.ndarray, b: np.ndarray) -> np.ndarray:
            perp = _unit(b - (np.einsum("Nni,Nni->Nn", b, a) / an**2)[..., None] * a)
            along = np.sqrt(np.maximum(an**2 - r * r, 0.0))
            return (r * r / an**2)[..., None] * a + (r * along / an)[..., None] * perp

        t1 = tangent(p, pn, i)
        t2 = tangent(i, i_n, p)
        cosang = np.clip(np.einsum("Nni,Nni->Nn", _unit(t1), _unit(t2)), -1.0, 1.0)
        arc = np.where(wraps, r * np.arccos(cosang), 0.0)
        wrapped_len = np.linalg.norm(p - t1, axis=-1) + arc + np.linalg.norm(i - t2, axis=-1)
        straight = np.sqrt(seg2)
        point = np.where(wraps[..., None], t1 + C, ins)
        direction = _unit(P[None] - point)
        self.insertion = ins
        self.tangent = point
        self.direction = direction
        self.moment = np.cross(point, direction)
        self.wraps = wraps
        self.arc = arc
        self.length = np.linalg.norm(P - O, axis=-1)[None, :] + np.where(wraps, wrapped_len, straight)

    def moment_matrix(self, lam: np.ndarray) -> np.ndarray:
        """G = (moment ⊙ λ) as (N, 3, n), mm·λ (``G @ F`` in N·mm for LR-equivalent forces F in N)."""
        return np.ascontiguousarray(np.swapaxes(self.moment * np.asarray(lam)[None, :, None], 1, 2))


def opensim_sphere_paths(rotations: np.ndarray, origin: np.ndarray, insertion: np.ndarray, pulley: np.ndarray,
                         centre: np.ndarray, radius: np.ndarray) -> OpenSimSpherePaths:
    """Paths for rotations (N, 3, 3), points (n, 3) mm, sphere centres (n, 3) mm (globe frame, primary
    position) and radii (n,) mm."""
    return OpenSimSpherePaths(rotations, origin, insertion, pulley, centre, radius)
