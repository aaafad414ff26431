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
    """

    __slots__ = ("insertion", "tangent", "direction", "moment", "wraps", "length", "arc")

    def __init__(self, **kw: np.ndarray):
        for k, v in kw.items():
            setattr(self, k, v)


def muscle_paths(
    rotations: np.ndarray,
    origin: np.ndarray,
    insertion: np.ndarray,
    pulley: np.ndarray,
    wrap_radius: np.ndarray,
) -> MusclePaths:
    """Compute paths for rotations (N, 3, 3) and muscles given by (n, 3) points and (n,) radii.

    ``insertion`` must already lie on its wrap sphere (``|insertion_i| = wrap_radius_i``).
    """
    ins = np.einsum("Nij,nj->Nni", rotations, insertion)  # (N, n, 3)
    p = np.broadcast_to(pulley, ins.shape)
    r = wrap_radius[None, :]
    r2 = r * r
    ip = np.einsum("Nni,Nni->Nn", ins, p)
    wraps = ip < r2
    cross = np.cross(ins, p)
    cnorm = np.linalg.norm(cross, axis=-1)
    safe_c = np.where(cnorm > 0, cnorm, 1.0)
    pi_vec = p - ins
    pi_len = np.linalg.norm(pi_vec, axis=-1)

    pn2 = np.einsum("ni,ni->n", pulley, pulley)[None, :]
    pn = np.sqrt(pn2)
    # In-plane unit vector perpendicular to P, pointing towards I.
    q = ins - (ip / pn2)[..., None] * p
    qn = np.linalg.norm(q, axis=-1, keepdims=True)
    qhat = q / np.where(qn > 0, qn, 1.0)
    free_len = np.sqrt(np.maximum(pn2 - r2, 0.0))  # |P − T|
    tan = (r2 / pn2)[..., None] * p + (r * free_len / pn)[..., None] * qhat
    arc_angle = np.arctan2(np.linalg.norm(np.cross(tan, ins), axis=-1), np.einsum("Nni,Nni->Nn", tan, ins))
    arc = np.where(wraps, r * arc_angle, 0.0)

    moment = np.where(
        wraps[..., None],
        r[..., None] * cross / safe_c[..., None],
        cross / np.where(pi_len > 0, pi_len, 1.0)[..., None],
    )
    moment = np.where((cnorm > 0)[..., None], moment, 0.0)
    point = np.where(wraps[..., None], tan, ins)
    d = p - point
    direction = d / np.linalg.norm(d, axis=-1, keepdims=True)
    o_p = np.linalg.norm(pulley - origin, axis=-1)[None, :]
    length = o_p + np.where(wraps, free_len + arc, pi_len)
    return MusclePaths(
        insertion=ins, tangent=point, direction=direction, moment=moment, wraps=wraps, length=length, arc=arc
    )
