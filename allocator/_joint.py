"""An OpenSim eye joint's rotational coordinates, expressed in our head frame.

OpenSim's ``CustomJoint`` turns the child (eye) frame relative to the parent frame by the body-fixed
sequence ``R(q) = exp(q₁ [a₁]) exp(q₂ [a₂]) exp(q₃ [a₃])`` (``SpatialTransform`` rotation1, 2, 3; ``aₖ`` in
the joint's parent frame). With ``A`` the map of that frame's vectors to head vectors, the globe rotation in
the head frame is ``A R(q) Aᵀ = Π exp(qₖ [A aₖ])``: the joint is fully described by the head-frame axes
``A aₖ`` in order. The angular velocity per unit ``q̇ₖ`` is ``(Π_{j<k} exp(q_j [A a_j])) A aₖ``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._errors import ModelError

__all__ = ["EyeJoint"]


@dataclass(frozen=True, eq=False)
class EyeJoint:
    """``name`` (the joint in the file), ``coordinates`` (names in rotation order), ``axes`` (k, 3) unit
    head-frame axes (right-hand rule), ``head_from_osim`` (3, 3) the map of OpenSim ground vectors to
    head vectors (derived from the file, see :func:`allocator.opensim.read_osim`), ``centre_m`` (3,) the
    joint centre in OpenSim ground (m), ``muscle_names`` the file's names of the model's muscles (our name →
    file name), used for the columns of the ``.sto`` files written for this model."""

    name: str
    coordinates: tuple[str, ...]
    axes: np.ndarray
    head_from_osim: np.ndarray
    centre_m: np.ndarray
    muscle_names: Mapping[str, str]

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> EyeJoint:
        keys = {"name", "coordinates", "head_from_osim", "centre_m", "muscle_names"}
        if not isinstance(data, Mapping) or set(data) != keys:
            raise ModelError("joint", f"must be an object with exactly {sorted(keys)}")
        mn = data["muscle_names"]
        if not isinstance(mn, Mapping) or not all(isinstance(k, str) and isinstance(v, str) for k, v in mn.items()):
            raise ModelError("joint.muscle_names", "must map our muscle names to the file's (strings)")
        coords = data["coordinates"]
        if not isinstance(coords, Sequence) or not 1 <= len(coords) <= 3:
            raise ModelError("joint.coordinates", "must list one to three {name, axis_head} objects")
        names, axes = [], []
        for k, c in enumerate(coords):
            if not isinstance(c, Mapping) or set(c) != {"name", "axis_head"} or not isinstance(c["name"], str):
                raise ModelError(f"joint.coordinates[{k}]", "must be an object with exactly name and axis_head")
            a = np.asarray(c["axis_head"], dtype=float)
            if a.shape != (3,) or not np.isfinite(a).all() or abs(np.linalg.norm(a) - 1) > 1e-9:
                raise ModelError(f"joint.coordinates[{k}].axis_head", "must be a unit 3-vector (head frame)")
            names.append(c["name"])
            axes.append(a)
        m = np.asarray(data["head_from_osim"], dtype=float)
        if m.shape != (3, 3) or np.abs(m @ m.T - np.eye(3)).max() > 1e-9 or np.linalg.det(m) < 0:
            raise ModelError("joint.head_from_osim", "must be a 3×3 rotation matrix")
        centre = np.asarray(data["centre_m"], dtype=float)
        if centre.shape != (3,) or not np.isfinite(centre).all():
            raise ModelError("joint.centre_m", "must be three finite numbers (m, OpenSim ground)")
        return cls(str(data["name"]), tuple(names), np.array(axes), m, centre, dict(mn))

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "coordinates": [{"name": n, "axis_head": a.tolist()} for n, a in zip(self.coordinates, self.axes)],
            "head_from_osim": self.head_from_osim.tolist(),
            "centre_m": self.centre_m.tolist(),
            "muscle_names": dict(self.muscle_names),
        }

    def index(self, coordinate: str) -> int:
        try:
            return self.coordinates.index(coordinate)
        except ValueError:
            raise ModelError("coordinate", f"unknown coordinate {coordinate!r}", choices=self.coordinates) from None

    def rotations(self, q_rad: np.ndarray) -> np.ndarray:
        """Globe rotations (N, 3, 3), head frame, for coordinate values ``q_rad`` (N, k) rad in
        :attr:`coordinates` order."""
        from scipy.spatial.transform import Rotation  # here: scipy.spatial costs 0.3 s at import

        q = np.atleast_2d(np.asarray(q_rad, dtype=float))
        out = np.broadcast_to(np.eye(3), (q.shape[0], 3, 3)).copy()
        for k, a in enumerate(self.axes):
            out = out @ Rotation.from_rotvec(np.outer(q[:, k], a)).as_matrix()
        return out

    def velocity_axes(self, q_rad: np.ndarray) -> np.ndarray:
        """Angular velocity (head frame) per unit rate of each coordinate: (N, k, 3)."""
        from scipy.spatial.transform import Rotation

        q = np.atleast_2d(np.asarray(q_rad, dtype=float))
        acc = np.broadcast_to(np.eye(3), (q.shape[0], 3, 3)).copy()
        out = np.empty((q.shape[0], len(self.axes), 3))
        for k, a in enumerate(self.axes):
            out[:, k] = acc @ a
            acc = acc @ Rotation.from_rotvec(np.outer(q[:, k], a)).as_matrix()
        return out
