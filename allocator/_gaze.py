"""Gaze specifications → rotation matrices of the globe (head-fixed frame of docs/model-and-frame.md).

A gaze is one of

* ``None`` — primary position (identity);
* ``{"horizontal_deg": h, "vertical_deg": v}`` — Fick angles of the line of sight: first ``h`` about the
  head's z axis (+ = adduction, towards the nose), then ``v`` about the carried x axis (+ = elevation).
  They fix only the direction of the line of sight ``d``; the torsion follows Listing's law: the globe
  turns from primary position by one rotation about an axis in the head's x–z plane (Listing's plane),
  ``axis = ŷ × d / |ŷ × d|``, ``angle = arccos(ŷ · d)``;
* ``{"rotation_vector_deg": [rx, ry, rz]}`` — an explicit rotation, axis × angle in degrees, head frame;
* ``{"matrix": [[...], [...], [...]]}`` — an explicit 3×3 rotation matrix (orthonormal, det +1) mapping
  globe-fixed coordinates in primary position to head coordinates.

For a left eye (``eye="left"``) the Fick angles keep their anatomical meaning (+h = adduction, i.e. a
rotation about −z in the head frame); explicit rotations are taken as given in the head frame.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
import math
from typing import Any

import numpy as np

from ._errors import GazeError
from ._limits import GAZE_LIMIT_DEG, GAZE_LIMIT_REASON

__all__ = ["gaze_rotations", "listing_rotation_matrices", "listing_rotation_tuple", "normalise_gaze", "MAX_FICK_DEG"]

#: Limit on Fick angles and rotation angles (degrees): the one set of limits in ``_limits.py``.
MAX_FICK_DEG = GAZE_LIMIT_DEG
_FICK_KEYS = ("horizontal_deg", "vertical_deg")
_FORMS = ("horizontal_deg/vertical_deg", "rotation_vector_deg", "matrix")
_MIRROR = np.diag([-1.0, 1.0, 1.0])


def listing_rotation_matrices(horizontal_deg: np.ndarray, vertical_deg: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) of Listing's-law gazes given by Fick angles (degrees), right eye.

    Line of sight ``d = Rz(h) Rx(v) ŷ = (-cos v sin h, cos v cos h, sin v)``; the rotation about
    ``k = (d_z, 0, -d_x)/s`` (``s = sqrt(d_x² + d_z²)`` = sin of the angle, ``d_y`` its cosine) in
    Rodrigues' closed form ``R = d_y I + s [k]× + (1 − d_y) k kᵀ``, where ``(1 − d_y)/s² = 1/(1 + d_y)``:

        R = [[d_y + d_z²/(1+d_y),  d_x, −d_x d_z/(1+d_y)],
             [−d_x,                d_y, −d_z            ],
             [−d_x d_z/(1+d_y),    d_z,  d_y + d_x²/(1+d_y)]]

    (no singularity: |h|, |v| ≤ 80° keep d_y > 0; primary position gives I).
    """
    h = np.radians(np.asarray(horizontal_deg, dtype=float)).reshape(-1)
    v = np.radians(np.asarray(vertical_deg, dtype=float)).reshape(-1)
    cv = np.cos(v)
    dx = -cv * np.sin(h)
    dy = cv * np.cos(h)
    dz = np.sin(v)
    c = 1.0 / (1.0 + dy)
    R = np.empty((h.size, 3, 3))
    R[:, 0, 0] = dy + dz * dz * c
    R[:, 0, 1] = dx
    R[:, 0, 2] = -dx * dz * c
    R[:, 1, 0] = -dx
    R[:, 1, 1] = dy
    R[:, 1, 2] = -dz
    R[:, 2, 0] = R[:, 0, 2]
    R[:, 2, 1] = dz
    R[:, 2, 2] = dy + dx * dx * c
    return R


def listing_rotation_tuple(horizontal_deg: float, vertical_deg: float, left: bool = False) -> tuple[float, ...]:
    """One Listing's-law rotation as a row-major 9-tuple of floats (the formula of
    :func:`listing_rotation_matrices`, in plain floats for single requests); ``left`` mirrors it
    (``M R M`` with ``M = diag(−1, 1, 1)``)."""
    h, v = math.radians(horizontal_deg), math.radians(vertical_deg)
    cv = math.cos(v)
    dx, dy, dz = -cv * math.sin(h), cv * math.cos(h), math.sin(v)
    c = 1.0 / (1.0 + dy)
    r02 = -dx * dz * c
    s = -1.0 if left else 1.0
    return (dy + dz * dz * c, s * dx, s * r02, -s * dx, dy, -dz, s * r02, dz, dy + dx * dx * c)


def _check_finite(field: str, arr: np.ndarray) -> None:
    if not np.all(np.isfinite(arr)):
        raise GazeError(field, "must be finite numbers (no NaN or infinity)")


def _as_float_array(field: str, value: Any, shape: tuple[int, ...] | None = None) -> np.ndarray:
    if isinstance(value, (str, bytes)) or value is None or isinstance(value, bool):
        raise GazeError(field, f"must be numbers, got {type(value).__name__}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GazeError(field, f"must be numbers ({exc})") from None
    if shape is not None and arr.shape != shape:
        raise GazeError(field, f"must have shape {shape}, got {arr.shape}")
    _check_finite(field, arr)
    return arr


def _check_fick(field: str, h: np.ndarray, v: np.ndarray) -> None:
    for name, a in (("horizontal_deg", h), ("vertical_deg", v)):
        _check_finite(f"{field}.{name}", a)
        if np.any(np.abs(a) > MAX_FICK_DEG):
            raise GazeError(f"{field}.{name}", f"must lie within ±{MAX_FICK_DEG:g} degrees ({GAZE_LIMIT_REASON})")


def _check_rotation_matrix(field: str, m: np.ndarray) -> None:
    err = np.abs(np.einsum("...ji,...jk->...ik", m, m) - np.eye(3)).max(axis=(-2, -1))
    if np.any(err > 1e-6) or np.any(np.linalg.det(m) < 0):
        raise GazeError(field, "must be a rotation matrix (orthonormal to 1e-6, determinant +1)")


def _matrix_angle_deg(m: np.ndarray) -> np.ndarray:
    """Rotation angle(s) of rotation matrices (..., 3, 3), degrees: cos θ = (tr R − 1) / 2."""
    return np.degrees(np.arccos(np.clip((np.trace(m, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)))


def _check_angle(field: str, angle_deg: Any) -> None:
    # 1e-9 so that a matrix built from an angle at the limit is not refused for rounding.
    worst = float(np.max(angle_deg))
    if worst > GAZE_LIMIT_DEG + 1e-9:
        raise GazeError(field, f"the rotation angle is {worst:.4g}°, at most {GAZE_LIMIT_DEG:g}° is accepted: {GAZE_LIMIT_REASON}")


def normalise_gaze(gaze: Any, field: str = "gaze") -> dict[str, Any] | None:
    """Validate one gaze mapping and return it in canonical form (floats, known keys only)."""
    if gaze is None:
        return None
    if hasattr(gaze, "to_dict"):
        gaze = gaze.to_dict()
    if not isinstance(gaze, Mapping):
        raise GazeError(field, f"must be a mapping of one of the forms {', '.join(_FORMS)}; got {type(gaze).__name__}")
    keys = set(gaze)
    if keys and keys <= set(_FICK_KEYS):
        h = _as_float_array(f"{field}.horizontal_deg", gaze.get("horizontal_deg", 0.0), ())
        v = _as_float_array(f"{field}.vertical_deg", gaze.get("vertical_deg", 0.0), ())
        _check_fick(field, h, v)
        return {"horizontal_deg": float(h), "vertical_deg": float(v)}
    if keys == {"rotation_vector_deg"}:
        r = _as_float_array(f"{field}.rotation_vector_deg", gaze["rotation_vector_deg"], (3,))
        _check_angle(f"{field}.rotation_vector_deg", np.linalg.norm(r))
        return {"rotation_vector_deg": [float(x) for x in r]}
    if keys == {"matrix"}:
        m = _as_float_array(f"{field}.matrix", gaze["matrix"], (3, 3))
        _check_rotation_matrix(f"{field}.matrix", m)
        _check_angle(f"{field}.matrix", _matrix_angle_deg(m))
        return {"matrix": m.tolist()}
    unknown = sorted(keys - set(_FICK_KEYS) - {"rotation_vector_deg", "matrix"})
    what = f"unknown key(s) {unknown}" if unknown else f"mixes or lacks forms (keys {sorted(keys)})"
    raise GazeError(field, f"{what}; use exactly one form", choices=_FORMS)


def _one_matrix(g: dict[str, Any] | None, eye: str) -> np.ndarray:
    if g is None:
        return np.eye(3)
    if "horizontal_deg" in g:
        return np.array(listing_rotation_tuple(g["horizontal_deg"], g["vertical_deg"], eye == "left")).reshape(3, 3)
    if "rotation_vector_deg" in g:
        from scipy.spatial.transform import Rotation  # here: scipy.spatial costs 0.3 s at import

        return Rotation.from_rotvec(g["rotation_vector_deg"], degrees=True).as_matrix()
    return np.asarray(g["matrix"], dtype=float)


def gaze_rotations(gaze: Any, eye: str = "right", field: str = "gaze") -> tuple[np.ndarray, bool]:
    """Rotation matrices for one gaze or many.

    Returns ``(R, batched)`` with ``R`` of shape (N, 3, 3) (N = 1 for a single gaze) and ``batched``
    telling whether the input described a sequence of gazes. Batched forms: a sequence of gaze
    mappings; an array (N, 2) of Fick ``[horizontal_deg, vertical_deg]``; an array (N, 3, 3) of
    rotation matrices.
    """
    if gaze is None or isinstance(gaze, Mapping) or hasattr(gaze, "to_dict"):
        return _one_matrix(normalise_gaze(gaze, field), eye)[None], False
    if isinstance(gaze, (str, bytes)):
        raise GazeError(field, "must be a mapping, a sequence of mappings, or an (N, 2) array of Fick angles")
    if isinstance(gaze, np.ndarray) or (
        isinstance(gaze, Sequence) and len(gaze) > 0 and not isinstance(gaze[0], Mapping) and gaze[0] is not None
    ):
        arr = _as_float_array(field, gaze)
        if arr.ndim == 2 and arr.shape[1] == 2:
            _check_fick(field, arr[:, 0], arr[:, 1])
            m = listing_rotation_matrices(arr[:, 0], arr[:, 1])
            return (_MIRROR @ m @ _MIRROR if eye == "left" else m), True
        if arr.ndim == 3 and arr.shape[1:] == (3, 3):
            _check_rotation_matrix(field, arr)
            _check_angle(field, _matrix_angle_deg(arr))
            return arr.copy(), True
        raise GazeError(field, f"an array of gazes must have shape (N, 2) or (N, 3, 3), got {arr.shape}")
    if isinstance(gaze, Sequence):
        mats = [_one_matrix(normalise_gaze(g, f"{field}[{k}]"), eye) for k, g in enumerate(gaze)]
        if not mats:
            raise GazeError(field, "an empty sequence of gazes")
        return np.stack(mats), True
    raise GazeError(field, f"unsupported gaze type {type(gaze).__name__}", choices=_FORMS)
