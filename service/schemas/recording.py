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

from allocator.recording.segments import REASONS
from allocator.temporal import HORIZONS

from .allocate import EchoedOptions, Status, TargetFields
from .common import Eye, RequestModel, ResponseModel, finite
from .hold import Physiology, PhysiologyUsed, Tissue, TissueUsed
from .sequence import TemporalConfig, TemporalUsed

__all__ = ["RecordingFields", "RecordingResponse", "FilterFields", "RecordingTemporal", "MAX_RECORDING_SAMPLES",
           "RecordingSaccade", "RecordingManifest"]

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


class RecordingSaccade(ResponseModel):
    """One detected saccade (allocator.recording.saccades.detect_saccades)."""

    start_index: int = Field(description="First sample of the saccade (index, count from 0).")
    end_index: int = Field(description="Last sample of the saccade (index, count from 0).")
    start_s: float = Field(description="Time of the first sample, s.")
    end_s: float = Field(description="Time of the last sample, s.")
    amplitude_deg: float = Field(description="Amplitude, degrees.")
    peak_speed_deg_s: float = Field(description="Peak angular speed, deg/s.")
    horizontal_deg: float = Field(description="Horizontal displacement, degrees (+ = adduction).")
    vertical_deg: float = Field(description="Vertical displacement, degrees (+ = elevation).")
    agonist: str | None = Field(None, description="The muscle whose tension rises most (the agonist).")
    peak_agonist_tension_N: float | None = Field(None, description="The agonist's peak tension in the saccade, N.")
    extra_agonist_tension_N: float | None = Field(None, description="Peak minus the tension at the saccade's start, N.")


#: A value of the recording's conversion record (screen geometry and units of a file source; empty for JSON).
ConversionValue = str | float | bool | None | dict[str, str | float | bool | None]


class RecordingSource(ResponseModel):
    """Where the samples came from."""

    name: str = Field(description="The source's name (\"request\" for this endpoint).")
    format: str = Field(description="Its format (\"json\" for this endpoint).")


class RecordingInput(ResponseModel):
    """Facts about the input recording (allocator.recording.Recording.summary)."""

    eye: Eye = Field(description="The recorded eye.")
    n_samples: int = Field(description="Samples (count).")
    duration_s: float = Field(description="Last time − first time, s.")
    sample_rate_hz: float = Field(description="Sampling rate, Hz.")
    missing_samples: int = Field(description="Samples with a missing angle (count).")
    blinks: int = Field(description="Tracker blink events (count).")
    blocks: int = Field(description="Recording blocks (count).")
    tracker_saccades: int = Field(description="Saccade events of the tracker (count).")
    conversion: dict[str, ConversionValue] = Field(description="How angles were derived (empty: given in degrees).")
    source: RecordingSource


class FilterUsed(ResponseModel):
    """The differentiation filter as used."""

    method: Literal["savgol", "butterworth"]
    window_ms: float = Field(description="Savitzky–Golay window, ms.")
    order: int = Field(description="Polynomial or filter order, dimensionless.")
    cutoff_hz: float = Field(description="Butterworth cut-off, Hz.")
    source: str = Field(description="Reference of the defaults.")


class RecordingOptionsUsed(ResponseModel):
    """The processing options as resolved."""

    strategy: str = Field(description="Strategy used.")
    strategy_options: EchoedOptions = Field(description="The strategy's options as given.")
    model: str = Field(description="Eye model name.")
    eye: Eye = Field(description="Eye the model describes.")
    physiology: PhysiologyUsed | None = Field(description="Physiology parameters used; null: off.")
    tissue: TissueUsed | None = Field(description="Tissue parameters used; null: off.")
    filter: FilterUsed
    margin_ms: float = Field(description="Trim at segment edges, ms.")
    gap_factor: float = Field(description="A gap longer than this many sample intervals splits a segment, dimensionless.")
    min_segment_ms: float = Field(description="Shortest segment kept, ms.")
    margin_source: str = Field(description="Where the margin default comes from.")
    filter_window_samples: int = Field(description="The filter window in samples (count).")
    temporal: RecordingTemporal | None = Field(None, description="The temporal options as given; null: each sample "
                                               "on its own.")


class RecordingTemporalResolved(TemporalUsed):
    """A recording's temporal options as resolved, with the horizon."""

    horizon: Literal[HORIZONS] = Field(description="The horizon used.")  # type: ignore[valid-type]


class RecordingTemporalUsed(RecordingTemporal):
    """A recording's temporal options as given, and as resolved."""

    resolved: RecordingTemporalResolved = Field(description="As resolved (rates per muscle, N/s).")


class RecordingAllocation(ResponseModel):
    """How the samples were allocated."""

    call: str = Field(description="The library call, in words.")
    physiology_boxes: list[str] = Field(default_factory=list, description="How steps outside their physiology box "
                                        "were handled, in words.")
    resolved_per_sample: int = Field(description="Samples re-solved one at a time (count).")
    temporal: RecordingTemporalUsed | None = Field(None, description="With temporal allocation: its options.")
    switches: int | None = Field(None, description="With temporal allocation: active-set changes (count).")
    limited_samples: dict[Literal["rate", "activation"], int] | None = Field(
        None, description="With temporal allocation: samples where a rate or activation limit binds (count).")


class RecordingSampleCounts(ResponseModel):
    """Sample counts."""

    total: int = Field(description="Samples (count).")
    in_segments: int = Field(description="Samples inside valid segments (count).")
    excluded: dict[Literal[REASONS], int] = Field(  # type: ignore[valid-type]
        description="Samples by reason of exclusion ('ok' = kept), count.")


class RecordingManifest(ResponseModel):
    """Inputs, options, assumptions (head-fixed), versions and counts of the run (the CLI's manifest.json
    without its timings)."""

    tool: str = Field(description="The producing tool.")
    version: str = Field(description="The allocator's version.")
    versions: dict[str, str] = Field(description="Versions of Python and the numeric packages.")
    input: RecordingInput
    assumptions: list[str] = Field(description="What the processing assumes, as sentences.")
    options: RecordingOptionsUsed
    allocation: RecordingAllocation
    samples: RecordingSampleCounts
    model_max_force_N: dict[str, float] = Field(description="The model's maximum force per muscle, N.")
    segments: int = Field(description="Valid segments (count).")
    saccades_detected: int = Field(description="Detected saccades (count).")
    status_counts: dict[Status, int] = Field(description="Samples by allocation status (count).")


class RecordingResponse(ResponseModel):
    """Per-sample columns (null outside the valid segments) and the run's manifest."""

    muscles: list[str] = Field(description="The model's muscle names, in its order.")
    samples: dict[str, list[Any]] = Field(description="Columns of allocator.recording.outputs (t_s, segment, excluded, "
                                          "adduction_deg, elevation_deg, omega_*_rad_s, speed_deg_s, alpha_*_rad_s2, "
                                          "torque_*_n_mm, tension_<muscle>_N, …, status, residual_*_n_mm); null "
                                          "where a value is undefined (outside segments).")
    segments: list[list[int]] = Field(description="Valid segments as [start, stop) sample indices (count).")
    saccades: list[RecordingSaccade] = Field(description="Detected saccades.")
    manifest: RecordingManifest = Field(description="Inputs, options, assumptions (head-fixed), versions, counts.")
