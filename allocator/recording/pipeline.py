"""``process_recording``: a tracker recording → per-sample kinematics, torques and muscle tensions.

Steps (each an option; defaults and their sources in the modules named):

1. read the file (:mod:`.asc`, :mod:`.edf`, :mod:`.table`) or take a :class:`~.recording.Recording`;
2. the eye's sign convention: rightward gaze is abduction for the right eye, adduction for the left
   (:func:`~.recording.anatomical_angles`); **the head is assumed fixed** (head-fixed frame of
   docs/model-and-frame.md: a head-free recording's gaze is eye-in-head only if the head did not move);
3. valid segments, never interpolated across (:mod:`.segments`);
4. zero-phase differentiation and Listing's-law orientation → R, ω, α (:mod:`.kinematics`);
5. torque components (:mod:`.loads`): inertia, tissue (viscous + elastic), passive muscle;
6. allocation, one segment at a time (no state across gaps), through the one call site
   :func:`.allocation.allocate_segment`: each sample on its own, or with ``temporal`` the segment as one
   sequence of :func:`allocator.allocate_sequence` (smoothing, rate limits, activation dynamics);
7. saccades and the main sequence (:mod:`.saccades`), validation against measurements (:mod:`.validation`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._api import resolve_model
from .._errors import OptionError
from .._model import EyeModel
from ..formulations import DEFAULT_STRATEGY
from ..dynamics.physiology import parse_physiology
from ..dynamics.tissue import parse_tissue
from .allocation import allocate_segment, parse_temporal
from .kinematics import FilterOptions, differentiate, orientation_kinematics, window_samples
from .loads import loads
from .recording import Recording, anatomical_angles
from .saccades import detect_saccades
from .segments import REASONS, find_segments

__all__ = ["RecordingResult", "process_recording", "read_recording", "FORMATS", "HEAD_FIXED"]

#: Recording file formats.
FORMATS = ("asc", "edf", "csv", "tsv", "parquet")
#: The assumption every output states.
HEAD_FIXED = ("head-fixed: gaze angles are taken as eye-in-head rotations (head frame of docs/model-and-frame.md); "
              "head movement, if any, is not removed")


def read_recording(path: str | Path, *, format: str | None = None, eye: str | None = None,
                   screen: dict[str, Any] | None = None, **table_options: Any) -> Recording:
    """Read a recording file. ``format``: one of :data:`FORMATS` (default: the suffix). ``eye`` chooses in
    a binocular file and is required for tables; ``screen`` is the geometry for pixels; ``table_options``
    go to :func:`.table.read_table` (``units``, ``time_column``, ``x_column``, ``y_column``, ``time_unit``)."""
    p = Path(path)
    fmt = (format or p.suffix.lower().lstrip(".")).lower()
    if fmt not in FORMATS:
        raise OptionError("format", f"unknown recording format {fmt!r}", choices=FORMATS)
    if fmt != "csv" and fmt != "tsv" and fmt != "parquet" and table_options:
        raise OptionError(f"{next(iter(table_options))}", f"is an option of table formats, not of {fmt}",
                          choices=("units", "time_column", "x_column", "y_column", "time_unit", "sample_rate_hz"))
    if fmt == "asc":
        from .asc import read_asc

        return read_asc(p, eye=eye, screen=screen)
    if fmt == "edf":
        from .edf import read_edf

        return read_edf(p, eye=eye, screen=screen)
    from .table import read_table

    if eye is None:
        raise OptionError("eye", "a table does not say which eye it records: give eye", choices=("right", "left"))
    return read_table(p, format=fmt, eye=eye, screen=screen, **table_options)


@dataclass(frozen=True, eq=False)
class RecordingResult:
    """Per-sample outputs (N rows, every sample of the recording; NaN / "" outside segments). Head frame;
    units in the names. ``segment`` (N,) id or −1, ``excluded`` (N,) reason (:data:`.segments.REASONS`),
    ``adduction_deg``/``elevation_deg`` the smoothed Fick angles, ``omega_rad_s``/``alpha_rad_s2`` (N, 3),
    ``torques`` name → (N, 3) N·mm (``inertial``, ``tissue_viscous``, ``tissue_elastic``,
    ``passive_muscle``, ``net``, ``active``), ``tensions_N``/``active_tensions_N``/``passive_tensions_N``
    (N, n) by :attr:`muscles`, ``status`` (N,), ``residual_n_mm`` (N, 3); ``segments`` [start, stop)
    index pairs; ``saccades`` (:func:`.saccades.detect_saccades`); ``validation`` (:mod:`.validation`);
    ``manifest`` (inputs, options, versions, hash); ``limits`` (N, n) object with ``temporal``: the limit
    bounding each muscle (rate, activation, upper, lower or ""), else None."""

    recording: Recording
    muscles: tuple[str, ...]
    segment: np.ndarray
    excluded: np.ndarray
    adduction_deg: np.ndarray
    elevation_deg: np.ndarray
    omega_rad_s: np.ndarray
    alpha_rad_s2: np.ndarray
    torques: dict[str, np.ndarray]
    tensions_N: np.ndarray
    active_tensions_N: np.ndarray
    passive_tensions_N: np.ndarray
    forces_N: np.ndarray
    status: np.ndarray
    residual_n_mm: np.ndarray
    segments: list[tuple[int, int]]
    saccades: list[dict]
    manifest: dict[str, Any]
    validation: dict[str, Any] = field(default_factory=dict)
    limits: np.ndarray | None = None

    @property
    def times_s(self) -> np.ndarray:
        return self.recording.times_s

    @property
    def speed_deg_s(self) -> np.ndarray:
        """|ω| in deg/s (N,)."""
        return np.degrees(np.linalg.norm(self.omega_rad_s, axis=1))

    def status_counts(self) -> dict[str, int]:
        vals, counts = np.unique(self.status[self.segment >= 0].astype(str), return_counts=True)
        return {str(v): int(c) for v, c in zip(vals, counts)}

    def columns(self) -> dict[str, np.ndarray]:
        """Flat per-sample columns (see :mod:`.outputs`)."""
        from .outputs import columns

        return columns(self)

    def write(self, out_dir: str | Path, *, plots: bool = True, formats: tuple[str, ...] = ("parquet", "csv", "sto")
              ) -> dict[str, Path]:
        """Write tables, ``.sto``, manifest, validation and plots into ``out_dir``; returns name → path."""
        from .outputs import write_all

        return write_all(self, Path(out_dir), plots=plots, formats=formats)


def _options_dict(**kw: Any) -> dict[str, Any]:
    return {k: (v.to_dict() if hasattr(v, "to_dict") else v) for k, v in kw.items()}


def process_recording(
    source: Recording | str | Path,
    *,
    format: str | None = None,
    eye: str | None = None,
    screen: dict[str, Any] | None = None,
    strategy: str = DEFAULT_STRATEGY,
    model: EyeModel | str | None = None,
    physiology: Any = True,
    tissue: Any = True,
    filter: FilterOptions | dict[str, Any] | None = None,
    margin_ms: float = 50.0,
    gap_factor: float = 1.5,
    min_segment_ms: float = 50.0,
    validate: bool = True,
    progress: bool = False,
    table_options: dict[str, Any] | None = None,
    temporal: Any = None,
    **options: Any,
) -> RecordingResult:
    """Muscle force histories from an eye-tracker recording (module docstring).

    ``source``: a file (``format`` asc | edf | csv | tsv | parquet, default its suffix) or a
    :class:`Recording`. ``eye`` (right | left): the recorded eye (required for tables and binocular
    files; for a Recording it overrides nothing — a different value is an error). ``screen``: pixel
    geometry ``{"width_px", "height_px", "width_cm", "height_cm", "distance_cm"}``. ``strategy`` and
    ``options``: any strategy of :func:`allocator.strategies` with its options. ``physiology``
    (default on: Thelen 2003) and ``tissue`` (default on: UPAT) as in :func:`allocator.hold` — a
    recorded eye is loaded by both. ``filter``: :class:`~.kinematics.FilterOptions` or its fields
    (default Savitzky–Golay order 2, 10 ms). ``margin_ms`` (default 50 ms), ``gap_factor`` (1.5),
    ``min_segment_ms`` (50 ms): :mod:`.segments`. ``validate``: compute the comparison with measured
    tensions (:mod:`.validation`). ``progress``: a rich progress bar over the segments. ``temporal``:
    None/False (default: every sample allocated on its own), True (the temporal allocation's defaults)
    or ``{"smoothing", "rate_limit_N_per_s", "activation_ms", "horizon"}`` as in
    :func:`allocator.allocate_sequence` — each valid segment one sequence (:mod:`.allocation`).
    """
    t_start = time.perf_counter()
    if isinstance(source, Recording):
        rec = source
        if eye is not None and eye != rec.eye:
            raise OptionError("eye", f"the recording is of the {rec.eye} eye, not the {eye} eye", choices=(rec.eye,))
    else:
        rec = read_recording(source, format=format, eye=eye, screen=screen, **(table_options or {}))
    t_read = time.perf_counter() - t_start
    m = resolve_model(model, rec.eye)
    params = parse_physiology(physiology)
    tparams = parse_tissue(tissue, m.globe_radius_mm)
    fopts = filter if isinstance(filter, FilterOptions) else FilterOptions(**(filter or {}))
    treq = parse_temporal(temporal)
    for name, v, lo in (("margin_ms", margin_ms, 0.0), ("gap_factor", gap_factor, 1.0), ("min_segment_ms", min_segment_ms, 0.0)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v < lo:
            raise OptionError(name, f"must be a number ≥ {lo:g}, got {v!r}")
    rate = rec.sample_rate_hz
    h_raw, v_raw = anatomical_angles(rec.rightward_deg, rec.upward_deg, rec.eye)
    seg, reason, segments = find_segments(
        rec.times_s, h_raw, v_raw, sample_rate_hz=rate, blinks=rec.blinks, saccades=rec.saccades,
        margin_ms=margin_ms, gap_factor=gap_factor, min_segment_ms=min_segment_ms,
        min_samples=window_samples(fopts, rate))
    N, n = rec.n_samples, m.n_muscles
    nan3 = lambda: np.full((N, 3), np.nan)  # noqa: E731
    nann = lambda: np.full((N, n), np.nan)  # noqa: E731
    h_s, v_s = np.full(N, np.nan), np.full(N, np.nan)
    omega, alpha = nan3(), nan3()
    torques = {k: nan3() for k in ("inertial", "tissue_viscous", "tissue_elastic", "passive_muscle", "net", "active")}
    tens, act, pas, forces = nann(), nann(), nann(), nann()
    status = np.full(N, "", dtype=object)
    resid = nan3()
    resolved = 0
    limits = np.full((N, n), "", dtype=object) if treq is not None else None
    how: set[str] = set()
    switches = 0
    tsettings: dict[str, Any] = {}
    from contextlib import nullcontext

    bar = _progress(progress, N)
    t_alloc = 0.0
    with bar if bar is not None else nullcontext():
        task = bar.add_task("allocating", total=int(sum(b - a for a, b in segments))) if bar is not None else None
        for a, b in segments:
            t = rec.times_s[a:b]
            dt = float(np.median(np.diff(t)))
            hh = differentiate(np.radians(h_raw[a:b]), dt, fopts, 1.0 / dt)
            vv = differentiate(np.radians(v_raw[a:b]), dt, fopts, 1.0 / dt)
            R, w, al = orientation_kinematics(*hh, *vv, rec.eye)
            h_s[a:b], v_s[a:b] = np.degrees(hh[0]), np.degrees(vv[0])
            omega[a:b], alpha[a:b] = w, al
            ld = loads(m, R, w, al, tparams, params)
            for k in torques:
                torques[k][a:b] = getattr(ld, k)
            t0 = time.perf_counter()
            fick = np.column_stack([h_s[a:b], v_s[a:b]])
            sa = allocate_segment(m, t, fick, R, ld.net, ld.active, strategy=strategy, options=options,
                                  physiology=params, state=ld.state, temporal=treq)
            t_alloc += time.perf_counter() - t0
            forces[a:b], act[a:b], status[a:b], resid[a:b] = sa.forces, sa.active_tensions, sa.status, sa.residual
            pas[a:b] = ld.passive_tensions
            tens[a:b] = sa.active_tensions + ld.passive_tensions
            resolved += sa.resolved_per_sample
            how.add(sa.physiology_boxes)
            if limits is not None:
                limits[a:b] = sa.limits
                switches += sa.switches
                tsettings = sa.settings
            if bar is not None:
                bar.update(task, advance=b - a)
    speed = np.degrees(np.linalg.norm(omega, axis=1))
    sacc = detect_saccades(rec.times_s, np.nan_to_num(speed), h_s, v_s, segments, tens, m.muscles)
    counts = {r: int((reason == k).sum()) for k, r in enumerate(REASONS)}
    from .. import __version__

    manifest = {
        "tool": "eye-muscle-allocator recording",
        "version": __version__,
        "versions": _versions(),
        "input": rec.summary(),
        "assumptions": [HEAD_FIXED,
                        f"eye: {rec.eye}; rightward gaze is {'abduction' if rec.eye == 'right' else 'adduction'} "
                        "for this eye (+h = adduction, +v = elevation in the outputs)",
                        "per-axis gaze angles taken as Fick angles (horizontal, then vertical) with Listing's-law "
                        "torsion (no torsion is measured by the tracker)",
                        "the globe is a uniform sphere: I α with no gyroscopic term"],
        "options": _options_dict(strategy=strategy, strategy_options=dict(options), model=m.name, eye=m.eye,
                                 temporal=None if treq is None else treq.to_dict(),
                                 physiology=None if params is None else params, tissue=None if tparams is None else tparams,
                                 filter=fopts, margin_ms=margin_ms, gap_factor=gap_factor,
                                 min_segment_ms=min_segment_ms, margin_source="segments.py docstring",
                                 filter_window_samples=window_samples(fopts, rate)),
        "allocation": _allocation_manifest(treq, tsettings, how, resolved, switches, limits),
        "samples": {"total": N, "in_segments": int((seg >= 0).sum()), "excluded": counts},
        "model_max_force_N": dict(zip(m.muscles, map(float, m.max_force))),
        "segments": len(segments),
        "saccades_detected": len(sacc),
        "status_counts": None,
        "timing_s": {"read": t_read, "allocate": t_alloc, "total": time.perf_counter() - t_start},
    }
    result = RecordingResult(rec, m.muscles, seg, np.array([REASONS[k] for k in reason], dtype=object), h_s, v_s,
                             omega, alpha, torques, tens, act, pas, forces, status, resid, segments, sacc, manifest,
                             limits=limits)
    manifest["status_counts"] = result.status_counts()
    if validate:
        from .validation import validate as _validate

        result.validation.update(_validate(result, strategy=strategy, model=m, physiology=physiology, tissue=tissue,
                                           options=options))
    manifest["timing_s"]["total"] = time.perf_counter() - t_start
    return result


#: How each segment met its per-sample physiology boxes (:class:`.allocation.SegmentAllocation`).
BOX_HANDLING = {
    "none": "no per-sample bounds (physiology off, or neither active bounds nor a tonic floor)",
    "per_row": "one batch with each sample's own box (the strategy's run_in_boxes: the engine's per-row bounds)",
    "re_solved": "the batch with the user's box, then the samples outside their own box re-solved with it",
    "allocate_at": "every sample through allocator.dynamics.allocate_at",
    "verified": "the sequence with the user's box; every sample's answer checked inside its own box (then exact)",
    "stepped": ("the sequence with the user's box, every sample checked inside its own box; each causal step "
                "outside it re-solved as one step with its own box from the previous forces, the sequence resumed "
                "after it"),
}


def _allocation_manifest(treq: Any, settings: dict[str, Any], how: set[str], resolved: int, switches: int,
                         limits: np.ndarray | None) -> dict[str, Any]:
    out: dict[str, Any] = {
        "call": ("allocator.allocate_batch per segment, each sample on its own" if treq is None else
                 "allocator.allocate_sequence per segment (no state across gaps; each starts from the static "
                 "answer of its first sample)"),
        "physiology_boxes": [BOX_HANDLING[h] for h in sorted(how)],
        "resolved_per_sample": resolved,
    }
    if treq is not None:
        out["temporal"] = {**treq.to_dict(), "resolved": settings}
        out["switches"] = switches
        out["limited_samples"] = {lab: int((limits == lab).any(axis=1).sum()) for lab in ("rate", "activation")}
    return out


def _progress(on: bool, total: int) -> Any:
    if not on:
        return None
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                    transient=True)


def _versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for pkg in ("numpy", "scipy", "pyarrow", "eyelinkio"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = "not installed"
    import platform

    out["python"] = platform.python_version()
    return out
