"""Generic tables: CSV, TSV (text, read line by line so an error names its line) and Parquet (pyarrow;
an error names the row).

Columns: a time column (``time_unit`` ``"s"`` or ``"ms"``) and two gaze columns, either in degrees
(``units="deg"``: rightward and upward gaze, tracker convention) or in pixels (``units="px"``: screen x
to the right, y downwards) with the screen geometry (``screen={"width_px", "height_px", "width_cm",
"height_cm", "distance_cm"}``, the pymovements atan conversion) or, with no geometry, the file's own
per-sample resolution columns (``rx``/``ry`` px/deg, EyeLink's) about a centre (``screen={"width_px",
"height_px"}`` or ``centre_px``). An empty cell, ``nan``, ``NA`` or ``.`` is a missing sample (NaN).
"""

from __future__ import annotations

import csv
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .._errors import OptionError, RecordingError
from .recording import EYES, Recording, file_sha256, pixels_to_degrees, resolution_to_degrees

__all__ = ["read_table", "screen_geometry", "TABLE_FORMATS", "UNITS", "DEFAULT_COLUMNS"]

TABLE_FORMATS = ("csv", "tsv", "parquet")
UNITS = ("deg", "px")
_MISSING = {"", "nan", "NaN", "NA", "na", "null", "None", "."}
#: Column names tried when none are given (first match wins), per role.
DEFAULT_COLUMNS = {
    "time": ("time_s", "time", "t", "timestamp", "time_ms"),
    "x": ("rightward_deg", "x_deg", "gaze_x", "x", "gx", "xpos"),
    "y": ("upward_deg", "y_deg", "gaze_y", "y", "gy", "ypos"),
    "rx": ("rx",),
    "ry": ("ry",),
}
_SCREEN_KEYS = ("width_px", "height_px", "width_cm", "height_cm", "distance_cm", "left_px", "top_px")


def screen_geometry(screen: Mapping[str, Any], coords: Any = None) -> dict[str, float]:
    """Validated screen geometry: ``width_px``, ``height_px`` (or from EyeLink ``GAZE_COORDS``
    ``coords`` = (left, top, right, bottom)), ``width_cm``, ``height_cm``, ``distance_cm`` (> 0)."""
    if not isinstance(screen, Mapping):
        raise OptionError("screen", f"must be a mapping of {', '.join(_SCREEN_KEYS[:5])}")
    unknown = sorted(set(screen) - set(_SCREEN_KEYS))
    if unknown:
        raise OptionError(f"screen.{unknown[0]}", "unknown screen field", choices=_SCREEN_KEYS)
    g: dict[str, float] = {"left_px": 0.0, "top_px": 0.0}
    if coords is not None:
        g.update(left_px=float(coords[0]), top_px=float(coords[1]), width_px=float(coords[2] - coords[0] + 1),
                 height_px=float(coords[3] - coords[1] + 1))
    for k in _SCREEN_KEYS:
        if k in screen:
            v = screen[k]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or \
                    (v <= 0 and not k.endswith(("left_px", "top_px"))):
                raise OptionError(f"screen.{k}", f"must be a number > 0, got {v!r}")
            g[k] = float(v)
    missing = [k for k in _SCREEN_KEYS[:5] if k not in g]
    if missing:
        raise OptionError(f"screen.{missing[0]}", "is needed to convert pixels to degrees (width/height in px and "
                                                  "cm, viewing distance in cm)")
    return g


def _pick(header: list[str], given: str | None, role: str, name: str, required: bool = True) -> int | None:
    if given is not None:
        if given not in header:
            raise RecordingError(f"{name}, line 1", f"no column {given!r} for the {role}", choices=header, line=1)
        return header.index(given)
    for cand in DEFAULT_COLUMNS[role]:
        if cand in header:
            return header.index(cand)
    if required:
        raise RecordingError(f"{name}, line 1", f"no {role} column found (tried {', '.join(DEFAULT_COLUMNS[role])}); "
                             "name it", choices=header, line=1)
    return None


def _read_text(p: Path, delimiter: str) -> tuple[list[str], list[list[str]], list[int]]:
    try:
        f = p.open(newline="", encoding="utf-8-sig")
    except OSError as exc:
        raise RecordingError(p.name, f"cannot read the file ({exc.strerror or exc})") from None
    with f:
        reader = csv.reader(f, delimiter=delimiter)
        rows: list[list[str]] = []
        lines: list[int] = []
        header: list[str] | None = None
        for row in reader:
            if not row or (len(row) == 1 and not row[0].strip()) or row[0].lstrip().startswith("#"):
                continue
            if header is None:
                header = [h.strip() for h in row]
                continue
            rows.append(row)
            lines.append(reader.line_num)
    if header is None:
        raise RecordingError(p.name, "empty file: no header line")
    return header, rows, lines


def _column(name: str, rows: list[list[str]], lines: list[int], k: int, label: str, width: int) -> np.ndarray:
    out = np.empty(len(rows))
    for j, row in enumerate(rows):
        if len(row) != width:
            raise RecordingError(f"{name}, line {lines[j]}", f"has {len(row)} fields, the header {width}",
                                 line=lines[j])
        s = row[k].strip()
        if s in _MISSING:
            out[j] = np.nan
            continue
        try:
            out[j] = float(s)
        except ValueError:
            raise RecordingError(f"{name}, line {lines[j]}", f"{label} must be a number, got {s!r}",
                                 line=lines[j]) from None
    return out


def read_table(
    path: str | Path,
    *,
    format: str | None = None,
    eye: str,
    units: str = "deg",
    time_column: str | None = None,
    x_column: str | None = None,
    y_column: str | None = None,
    time_unit: str = "s",
    screen: Mapping[str, Any] | None = None,
    sample_rate_hz: float | None = None,
) -> Recording:
    """Read a CSV/TSV/Parquet gaze table (module docstring). ``eye`` is required (a table does not say
    it). Column names default to the first match in :data:`DEFAULT_COLUMNS`."""
    p = Path(path)
    name = p.name
    fmt = (format or p.suffix.lower().lstrip(".")).lower()
    if fmt not in TABLE_FORMATS:
        raise OptionError("format", f"unknown table format {fmt!r}", choices=TABLE_FORMATS)
    if eye not in EYES:
        raise OptionError("eye", f"a table does not say which eye it records: give eye, got {eye!r}", choices=EYES)
    if units not in UNITS:
        raise OptionError("units", f"unknown gaze units {units!r}", choices=UNITS)
    if time_unit not in ("s", "ms"):
        raise OptionError("time_unit", f"unknown time unit {time_unit!r}", choices=("s", "ms"))
    row_word = "line"
    if fmt == "parquet":
        cols, header = _read_parquet(p)
        row_word = "row"
        get = lambda k, label: cols[header[k]]  # noqa: E731
    else:
        header, rows, lines = _read_text(p, "," if fmt == "csv" else "\t")
        get = lambda k, label: _column(name, rows, lines, k, label, len(header))  # noqa: E731
    it = _pick(header, time_column, "time", name)
    ix = _pick(header, x_column, "x", name)
    iy = _pick(header, y_column, "y", name)
    t = get(it, "time")
    x = get(ix, "gaze x")
    y = get(iy, "gaze y")
    if t.size < 2:
        raise RecordingError(name, f"needs at least 2 samples, got {t.size}")
    bad_t = np.flatnonzero(~np.isfinite(t))
    if bad_t.size:
        r = int(bad_t[0])
        where = f"{name}, {row_word} {lines[r] if fmt != 'parquet' else r + 1}"
        raise RecordingError(where, "the time is missing", line=lines[r] if fmt != "parquet" else None)
    dec = np.flatnonzero(np.diff(t) <= 0)
    if dec.size:
        r = int(dec[0]) + 1
        ln = lines[r] if fmt != "parquet" else None
        raise RecordingError(f"{name}, {row_word} {ln if ln is not None else r + 1}",
                             f"time {t[r]:g} {time_unit} does not increase (previous {t[r - 1]:g})", line=ln)
    t_s = t / 1000.0 if time_unit == "ms" else t
    t0 = float(t_s[0])
    if units == "deg":
        right, up = x, y
        conversion: dict[str, Any] = {"method": "degrees given in the file (rightward, upward)"}
    elif screen is not None and {"width_cm", "height_cm", "distance_cm"} & set(screen):
        g = screen_geometry(screen)
        right = pixels_to_degrees(x - g["left_px"], g["width_px"], g["width_cm"], g["distance_cm"])
        up = -pixels_to_degrees(y - g["top_px"], g["height_px"], g["height_cm"], g["distance_cm"])
        conversion = {"method": "screen geometry, atan per axis (as pymovements pix2deg)", **g}
    else:
        irx = _pick(header, None, "rx", name, required=False)
        iry = _pick(header, None, "ry", name, required=False)
        if irx is None or iry is None or not screen or "width_px" not in screen or "height_px" not in screen:
            raise OptionError("screen", "pixels need the screen geometry (width_px, height_px, width_cm, height_cm, "
                                        "distance_cm), or the file's rx/ry resolution columns with width_px and "
                                        "height_px for the centre")
        rx, ry = get(irx, "rx"), get(iry, "ry")
        cx, cy = (float(screen["width_px"]) - 1) / 2, (float(screen["height_px"]) - 1) / 2
        right = resolution_to_degrees(x, cx, rx)
        up = -resolution_to_degrees(y, cy, ry)
        conversion = {"method": "the file's per-sample resolution (rx, ry px/deg)", "centre_px": [cx, cy],
                      "median_resolution_px_per_deg": [float(np.nanmedian(rx)), float(np.nanmedian(ry))]}
    hz = float(sample_rate_hz) if sample_rate_hz else 1.0 / float(np.median(np.diff(t_s)))
    return Recording(
        times_s=t_s - t0, rightward_deg=np.asarray(right, dtype=float), upward_deg=np.asarray(up, dtype=float),
        eye=eye, sample_rate_hz=hz, blocks=np.array([[0.0, float(t_s[-1] - t0)]]), conversion=conversion,
        source={"name": name, "format": fmt, "sha256": file_sha256(p),
                "columns": {"time": header[it], "x": header[ix], "y": header[iy]}, "time_unit": time_unit,
                "units": units},
    )


def _read_parquet(p: Path) -> tuple[dict[str, np.ndarray], list[str]]:
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(p)
    except (OSError, ValueError) as exc:
        raise RecordingError(p.name, f"not a readable Parquet file ({exc})") from None
    cols: dict[str, np.ndarray] = {}
    for n in table.column_names:
        c = table.column(n)
        try:
            cols[n] = c.to_numpy(zero_copy_only=False).astype(float)
        except (ValueError, TypeError):
            cols[n] = _object_column(p.name, n, c.to_pylist())
    return cols, list(table.column_names)


def _object_column(name: str, col: str, values: list[Any]) -> np.ndarray:
    out = np.empty(len(values))
    for r, v in enumerate(values):
        if v is None or (isinstance(v, str) and v.strip() in _MISSING):
            out[r] = np.nan
            continue
        try:
            out[r] = float(v)
        except (TypeError, ValueError):
            raise RecordingError(f"{name}, row {r + 1}", f"column {col!r} must be a number, got {v!r}") from None
    return out
