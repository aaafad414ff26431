"""Input limits shared by the library, the CLI and the service (one place, one reason).

The same numbers bound every way in: :func:`allocator.allocate` and friends, ``eye-alloc`` (whose
arguments go through the library), request files of ``eye-alloc compare`` and the HTTP service's
request schemas, which import them from here.
"""

from __future__ import annotations

__all__ = ["GAZE_LIMIT_DEG", "GAZE_LIMIT_REASON"]

#: Largest accepted gaze, degrees: each Fick angle (horizontal, vertical), and the rotation angle of
#: an explicit rotation (rotation vector or matrix).
GAZE_LIMIT_DEG = 50.0

#: Why: the human oculomotor range is about ±50° to ±55° from primary position (Guitton & Volle,
#: J. Neurophysiol. 58:427, 1987); beyond it the straight-line-and-pulley geometry of the bundled
#: models (tabulated for gazes near primary position) is an extrapolation, not a model of an eye.
GAZE_LIMIT_REASON = (
    f"gaze is limited to ±{GAZE_LIMIT_DEG:g}° from primary position, the human oculomotor range; "
    "beyond it the bundled muscle-path geometry is an extrapolation"
)
