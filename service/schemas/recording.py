"""POST /v1/recording: a small tracker recording as JSON → per-sample torques and muscle tensions.

The samples are given in the tracker's convention, already in degrees: ``times_s`` (s, increasing),
``rightward_deg`` and ``upward_deg`` (null = a missing sample: blink, track loss); ``eye`` is required
(rightward gaze is abduction for the right eye, adduction for the left). Optional ``blinks_s``
([start, end] s) mark tracker blink events. Processing is :func:`allocator.process_recording`'s (same
options and defaults; the head is assumed fixed); the comparison with measured tensions, the files and
the plots are the CLI's and the library's, not the service's.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from allocator.temporal import HORIZONS

from .common import RequestModel, ResponseModel, finite
from .hold import Physiology, Tissue
from .allocate import TargetFields
from .sequence import TemporalConfig

__all__ = ["RecordingFields", "RecordingResponse", "FilterFields", "RecordingTemporal", "MAX_RECORDING_SAMPLES"]

#: Samples per request at most (a 20 s recording at 1 kHz; the cost budget may refuse fewer).
MAX_RECORDING_SAMPLES = 20_000

Angle = finite(ge=-360.0, le=360.0) | None


class FilterFields(RequestModel):
    """The zero-phase differentiation filter (allocator.recording.kinematics)."""

    method: Literal["savgol", "butterworth"] = Field("savgol", description="Savitzky–Golay (default) or Butterworth.")
    window_ms: finite(gt=0.0, le=1000.0) = Field(10.0, description="Savitzky–Golay window, ms (default 10).")
    order: int = Field(2, ge=1, le=8, strict=True, description="SG polynomial order (≥ 2) or Butterworth order, dimensionless.")
    cutoff_hz: finite(gt=0.0, le=10000.0) = Field(75.0, description="Butterworth cut-off, Hz (default 75).")


class RecordingTemporal(TemporalConfig):
    """The temporal allocation of each valid segment (``allocator.allocate_sequence``; no state across gaps)."""

    horizon: Literal[HORIZONS] = Field(  # type: ignore[valid-type]
        "causal", description="'causal': step after step; 'whole': one QP over each segment (offline, zero lag).")


class RecordingFields(TargetFields):
    """The fields of a recording request besides ``strategy`` and ``options``."""

    eye: Literal["right", "left"] = Field(description="The recorded eye (required).")
    times_s: list[finite(ge=-1e9, le=1e9)] = Field(min_length=2, max_length=MAX_RECORDING_SAMPLES,  # type: ignore[valid-type]
                                                   description="Sample times, s, increasing.")
    rightward_deg: list[Angle] = Field(min_length=2, max_length=MAX_RECORDING_SAMPLES,  # type: ignore[valid-type]
                                       description="Rightward gaze, degrees (tracker convention); null = missing.")
    upward_deg: list[Angle] = Field(min_length=2, max_length=MAX_RECORDING_SAMPLES,  # type: ignore[valid-type]
                                    description="Upward gaze, degrees; null = missing.")
    sample_rate_hz: finite(gt=0.0, le=100000.0) | None = Field(None, description="Sampling rate, Hz (default: from the times).")
    blinks_s: list[list[finite(ge=-1e9, le=1e9)]] = Field(default_factory=list, max_length=10_000,  # type: ignore[valid-type]
                                                          description="Tracker blink events [start, end], s.")
    physiology: Physiology = True
    tissue: Tissue = True
    filter: FilterFields = Field(default_factory=FilterFields)
    margin_ms: finite(ge=0.0, le=10000.0) = Field(50.0, description="Trim at segment edges, ms (default 50).")
    temporal: RecordingTemporal | None = Field(
        None, description="Allocate each valid segment as one sequence with smoothing, rate limits and activation "
        "dynamics (as POST /v1/allocate/sequence's temporal, plus horizon); null (default): each sample on its own. "
        "The samples' limit labels are then the columns limit_<muscle>.")


class RecordingResponse(ResponseModel):
    """Per-sample columns (null outside the valid segments) and the run's manifest."""

    muscles: list[str] = Field(description="The model's muscle names, in its order.")
    samples: dict[str, list[Any]] = Field(description="Columns of allocator.recording.outputs (t_s, segment, excluded, "
                                          "adduction_deg, elevation_deg, omega_*_rad_s, speed_deg_s, alpha_*_rad_s2, "
                                          "torque_*_n_mm, tension_<muscle>_N, …, status, residual_*_n_mm); null "
                                          "where a value is undefined (outside segments).")
    segments: list[list[int]] = Field(description="Valid segments as [start, stop) sample indices (count).")
    saccades: list[dict[str, Any]] = Field(description="Detected saccades (amplitude deg, peak speed deg/s, agonist, tensions N).")
    manifest: dict[str, Any] = Field(description="Inputs, options, assumptions (head-fixed), versions, counts.")
