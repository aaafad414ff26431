"""A tracker recording as read from a file: sample times, gaze angles, blinks, blocks, and where the
angles came from.

Gaze here is in the **tracker's (world) convention**, the same for both eyes: ``rightward_deg`` (+ =
the subject looks to his or her right) and ``upward_deg`` (+ = up). Which eye turns which way is
applied later (:func:`anatomical_angles`): rightward gaze is **abduction for the right eye and
adduction for the left eye**. Missing samples (blinks, track loss) are NaN.

Pixel → degree conversions, each said in the result's ``conversion``:

* screen geometry (width/height in px and cm, viewing distance D in cm), as pymovements'
  ``pix2deg`` does: the offset from the screen centre ``(res − 1)/2`` px is turned into cm and the
  angle is ``atan2(offset_cm, D)`` per axis (:func:`pixels_to_degrees`);
* the tracker's own resolution r (px/deg; EyeLink's per-sample ``rx``/``ry`` or each block's ``END``
  ``RES``): ``(px − centre)/r`` (:func:`resolution_to_degrees`).

Screen y grows downwards, so ``upward = −(y − centre)``. The two per-axis angles are then taken as
Fick angles (horizontal, then vertical) of the line of sight; for a point (x, y) on a flat screen the
exact Fick elevation is ``atan(y / √(D² + x²))``, which differs from the per-axis ``atan(y / D)`` by
0.5° at (15°, 15°): an approximation of every per-axis conversion (trackers' included), stated in the
manifest.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._errors import OptionError, RecordingError

__all__ = ["Recording", "EYES", "pixels_to_degrees", "resolution_to_degrees", "anatomical_angles", "file_sha256"]

#: The eyes a recording can be of.
EYES = ("right", "left")


@dataclass(frozen=True, eq=False)
class Recording:
    """One eye's samples. ``times_s`` (N,) s from the first sample, increasing; ``rightward_deg``,
    ``upward_deg`` (N,) degrees, NaN where missing; ``eye`` ``"right"``/``"left"``; ``sample_rate_hz``
    (the file's stated rate, else the median step's); ``blinks`` and ``blocks`` (k, 2) [start, end] s;
    ``saccades`` (k, 2) the tracker's own saccade events (s; empty when the file has none) with their
    peak velocities ``saccade_peak_deg_s`` (tracker's, NaN if absent); ``conversion`` how the angles
    were obtained (a mapping, written to the manifest); ``source`` the file's name, format, hash and
    header facts."""

    times_s: np.ndarray
    rightward_deg: np.ndarray
    upward_deg: np.ndarray
    eye: str
    sample_rate_hz: float
    blinks: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    blocks: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    saccades: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    saccade_peak_deg_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    conversion: dict[str, Any] = field(default_factory=dict)
    source: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = np.asarray(self.times_s, dtype=float)
        name = str(self.source.get("name", "recording"))
        if t.ndim != 1 or t.size < 2:
            raise RecordingError(name, f"needs at least 2 samples, got {t.size}")
        if not np.all(np.isfinite(t)):
            raise RecordingError(name, "sample times must be finite")
        bad = np.flatnonzero(np.diff(t) <= 0)
        if bad.size:
            k = int(bad[0]) + 1
            raise RecordingError(name, f"sample times must increase; sample {k} (t = {t[k]:.6g} s) does not")
        for a in ("rightward_deg", "upward_deg"):
            if np.asarray(getattr(self, a)).shape != t.shape:
                raise RecordingError(name, f"{a} has {np.asarray(getattr(self, a)).size} values, times {t.size}")
        if self.eye not in EYES:
            raise OptionError("eye", f"unknown eye {self.eye!r}", choices=EYES)
        if not (np.isfinite(self.sample_rate_hz) and self.sample_rate_hz > 0):
            raise RecordingError(name, f"sample rate must be > 0 Hz, got {self.sample_rate_hz!r}")

    @property
    def n_samples(self) -> int:
        return int(np.asarray(self.times_s).size)

    @property
    def duration_s(self) -> float:
        return float(self.times_s[-1] - self.times_s[0])

    def summary(self) -> dict[str, Any]:
        """JSON-ready facts about the recording (for the manifest)."""
        missing = ~(np.isfinite(self.rightward_deg) & np.isfinite(self.upward_deg))
        return {
            "eye": self.eye,
            "n_samples": self.n_samples,
            "duration_s": self.duration_s,
            "sample_rate_hz": float(self.sample_rate_hz),
            "missing_samples": int(missing.sum()),
            "blinks": int(len(self.blinks)),
            "blocks": int(len(self.blocks)),
            "tracker_saccades": int(len(self.saccades)),
            "conversion": self.conversion,
            "source": self.source,
        }


def pixels_to_degrees(px: np.ndarray, resolution_px: float, size_cm: float, distance_cm: float,
                      origin: str = "center") -> np.ndarray:
    """pymovements' ``pix2deg`` per axis: ``atan2((px − c) · size_cm/resolution_px, distance_cm)`` in
    degrees, c = (resolution_px − 1)/2 for ``origin="center"`` (pixel coordinates from the screen's
    left/top edge) or 0 for ``"origin"`` (pixels already centred)."""
    for name, v in (("resolution_px", resolution_px), ("size_cm", size_cm), ("distance_cm", distance_cm)):
        if not (isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) and v > 0):
            raise OptionError(f"screen.{name}", f"must be a number > 0, got {v!r}")
    if origin not in ("center", "origin"):
        raise OptionError("screen.origin", f"unknown origin {origin!r}", choices=("center", "origin"))
    c = (resolution_px - 1.0) / 2.0 if origin == "center" else 0.0
    cm = (np.asarray(px, dtype=float) - c) * (size_cm / resolution_px)
    return np.degrees(np.arctan2(cm, distance_cm))


def resolution_to_degrees(px: np.ndarray, centre_px: float, px_per_deg: np.ndarray | float) -> np.ndarray:
    """``(px − centre)/r`` degrees for a tracker resolution r (px/deg, scalar or per sample)."""
    r = np.asarray(px_per_deg, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = (np.asarray(px, dtype=float) - centre_px) / r
    return np.where(np.isfinite(r) & (r > 0), out, np.nan)


def anatomical_angles(rightward_deg: np.ndarray, upward_deg: np.ndarray, eye: str) -> tuple[np.ndarray, np.ndarray]:
    """(adduction_deg, elevation_deg): the library's Fick angles (+h adduction, +v elevation). Rightward
    gaze is abduction (−h) for the right eye and adduction (+h) for the left eye."""
    if eye not in EYES:
        raise OptionError("eye", f"unknown eye {eye!r}", choices=EYES)
    sign = -1.0 if eye == "right" else 1.0
    return sign * np.asarray(rightward_deg, dtype=float), np.asarray(upward_deg, dtype=float)


def file_sha256(path: str | Path) -> str:
    """SHA-256 (hex) of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
