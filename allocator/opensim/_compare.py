"""OpenSim motions as comparison requests, and comparisons written back as ``.sto`` files.

:func:`motion_requests` turns a motion (:class:`~allocator.opensim.Motion`) into the holding torques
``T = K φ`` (N·mm, head frame; φ the rotation vector of each row's orientation, rad; K the orbital
stiffness, N·mm/rad) at those orientations — the ``gaze-grid`` suite's load along a recorded path.
Comparison requests carry Fick gazes with Listing's-law torsion, so each row's orientation must obey
Listing's law (to ``listing_tol_deg``); a row with other torsion is a :class:`~allocator.GazeError` naming
it, never a silent change of the orientation.

:func:`comparison_storages` writes one ``.sto`` per strategy: ``<muscle>.activation`` (tension λF over that
muscle's maximum isometric force, dimensionless) and ``<muscle>`` (tension, N), one row per request at its
time (s) — the motion's times, or the request index when there are none.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from .._errors import GazeError
from .._gaze import listing_rotation_matrices
from ._storage import Motion, _osim_names, write_storage

__all__ = ["comparison_storages", "motion_requests"]

_MIRROR = np.diag([-1.0, 1.0, 1.0])


def fick_from_rotations(rotations: np.ndarray, eye: str = "right", listing_tol_deg: float = 1e-6) -> np.ndarray:
    """Fick ``[horizontal_deg, vertical_deg]`` (N, 2) of the lines of sight of rotations (N, 3, 3), checking
    that each orientation is the Listing's-law one for its line of sight (angle between them ≤ tol, deg)."""
    from scipy.spatial.transform import Rotation  # here: scipy.spatial costs 0.3 s at import

    R = np.asarray(rotations, dtype=float)
    Rr = _MIRROR @ R @ _MIRROR if eye == "left" else R
    d = Rr[:, :, 1]  # R ŷ
    v = np.degrees(np.arcsin(np.clip(d[:, 2], -1.0, 1.0)))
    h = np.degrees(np.arctan2(-d[:, 0], d[:, 1]))
    L = listing_rotation_matrices(h, v)
    off = np.degrees(Rotation.from_matrix(np.einsum("nji,njk->nik", L, Rr)).magnitude())
    bad = np.flatnonzero(off > listing_tol_deg)
    if bad.size:
        k = int(bad[0])
        raise GazeError(f"motion[{k}]", f"its torsion departs from Listing's law by {off[k]:.3g}° (> {listing_tol_deg:g}°); "
                                        "comparison requests are Fick gazes with Listing's-law torsion")
    return np.column_stack([h, v])


def motion_requests(motion: Motion, model: Any, *, stiffness: float = 2.225, listing_tol_deg: float = 1e-6) -> Any:
    """A :class:`~allocator.comparison.RequestSet` of holding torques ``K φ`` along ``motion`` (module doc)."""
    from scipy.spatial.transform import Rotation

    from ..comparison.requests import RequestSet

    gazes = fick_from_rotations(motion.rotations, model.eye, listing_tol_deg)
    T = float(stiffness) * Rotation.from_matrix(motion.rotations).as_rotvec()
    labels = tuple(f"t={t:.6g}s" for t in motion.times_s)
    return RequestSet(T, gazes, labels, {"kind": "opensim-motion", "path": motion.source,
                                         "coordinates": list(motion.coordinates),
                                         "stiffness_Nmm_per_rad": float(stiffness)})


def comparison_storages(result: Any, out_dir: str | Path, *, times_s: Any = None) -> list[Path]:
    """Write ``<strategy>.sto`` per strategy of a :class:`~allocator.comparison.Comparison` into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    n = len(result.requests)
    t = np.arange(n, dtype=float) if times_s is None else np.asarray(times_s, dtype=float)
    names = _osim_names(result.model, result.muscles)
    written = []
    for label in result.labels:
        ten = result.tensions(label)
        act = ten / np.asarray(result.model.max_force)[None, :]
        cols = {f"{m}.activation": act[:, i] for i, m in enumerate(names)}
        cols.update({m: ten[:, i] for i, m in enumerate(names)})
        stem = re.sub(r"[^A-Za-z0-9_.=-]+", "_", label)
        written.append(write_storage(out / f"{stem}.sto", t, cols, name=f"eye-muscle-allocator compare {label}",
                                     extra_header={"strategy": label, "model": result.model.name,
                                                   "time_column": "s" if times_s is not None else "request index"}))
    return written
