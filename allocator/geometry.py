"""Gaze and muscle-path geometry, public tier 2 (what :meth:`allocator.EyeModel.moment_matrix` is built on).

Gazes: Fick angles in degrees (horizontal + adduction, vertical + elevation) with Listing's-law
torsion, or rotation matrices; :func:`gaze_rotations` turns any accepted gaze into (N, 3, 3) matrices.
Paths: origin → pulley → tangent point → arc → insertion on the wrap sphere (:class:`MusclePaths`).
Units: deg, mm; head frame of docs/model-and-frame.md.
"""

from ._limits import GAZE_LIMIT_DEG, GAZE_LIMIT_REASON
from ._gaze import MAX_FICK_DEG, gaze_rotations, listing_rotation_matrices, normalise_gaze
from ._geometry import MusclePaths, muscle_paths

__all__ = ["GAZE_LIMIT_DEG", "GAZE_LIMIT_REASON", "MAX_FICK_DEG", "MusclePaths", "gaze_rotations", "listing_rotation_matrices", "muscle_paths", "normalise_gaze"]
