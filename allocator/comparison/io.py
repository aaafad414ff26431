"""Request files in (CSV/TSV, JSON Lines, Parquet) and comparison files out (Parquet, CSV, Markdown, manifest).

What spreadsheets and lab scripts write reads as it is: UTF-8 with or without a byte-order mark; a CSV
separated by commas, semicolons, tabs or vertical bars (the header line decides, :data:`CSV_DELIMITERS`;
with a semicolon or tab the decimal comma of European locales is read too); JSON Lines whose rows omit
the optional keys (a row without gaze is in primary position).

Request file schema (every format): columns ``torque_x, torque_y, torque_z`` (N·mm, head frame: +x
elevation, +y extorsion, +z adduction for a right eye), optionally ``gaze_horizontal_deg,
gaze_vertical_deg`` (Fick degrees, + adduction / + elevation, Listing torsion; both or neither; within
±50°, ``allocator.geometry.GAZE_LIMIT_DEG``) and ``label`` (text). No other columns. Numbers must be finite. Rows are numbered from 1 in error
messages (CSV: the header is line 1, so row r is on line r + 1).

A malformed file raises :class:`RequestFileError` naming the row and column, before anything is written.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import platform
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .._errors import AllocatorError
from .._gaze import MAX_FICK_DEG
from .._limits import GAZE_LIMIT_REASON
from .comparison import Comparison
from .requests import GAZE_COLUMNS, LABEL_COLUMN, REQUEST_COLUMNS, TIME_COLUMN, RequestSet

__all__ = ["RequestFileError", "read_requests", "write_comparison", "INPUT_FORMATS", "CSV_DELIMITERS", "file_sha256"]

#: Request-file formats read by :func:`read_requests` (by file extension).
INPUT_FORMATS = ("csv", "tsv", "jsonl", "parquet")
_EXTENSIONS = {".csv": "csv", ".tsv": "tsv", ".tab": "tsv", ".jsonl": "jsonl", ".ndjson": "jsonl", ".parquet": "parquet", ".pq": "parquet"}
_KNOWN = REQUEST_COLUMNS + GAZE_COLUMNS + (LABEL_COLUMN, TIME_COLUMN)


class RequestFileError(AllocatorError):
    """A request file is unreadable or does not follow the schema; ``row`` (1-based) and ``column``
    say where (either may be ``None`` for whole-file problems)."""

    def __init__(self, path: Path, message: str, *, row: int | None = None, column: str | None = None,
                 line: int | None = None, choices: Any = None):
        self.row, self.column, self.path = row, column, path
        where = path.name
        if row is not None:
            where += f": row {row}" + (f" (line {line})" if line is not None else "")
        if column is not None:
            where += f"{',' if row is not None else ':'} column {column}"
        super().__init__(where, message, choices=choices)


def file_sha256(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _format_of(path: Path, fmt: str | None) -> str:
    if fmt is not None:
        if fmt not in INPUT_FORMATS:
            raise RequestFileError(path, f"unknown input format {fmt!r}", choices=INPUT_FORMATS)
        return fmt
    f = _EXTENSIONS.get(path.suffix.lower())
    if f is None:
        raise RequestFileError(path, f"cannot tell the format from the extension {path.suffix!r}; use one of "
                                     f"{', '.join(sorted(_EXTENSIONS))} or give the format", choices=INPUT_FORMATS)
    return f


def _check_header(path: Path, columns: list[str]) -> None:
    for c in columns:
        if c not in _KNOWN:
            raise RequestFileError(path, "unknown column", column=repr(c), choices=_KNOWN)
    for c in REQUEST_COLUMNS:
        if c not in columns:
            raise RequestFileError(path, "is required but missing", column=c, choices=_KNOWN)
    have = [c in columns for c in GAZE_COLUMNS]
    if any(have) and not all(have):
        raise RequestFileError(path, "give both gaze columns or neither", column=GAZE_COLUMNS[have.index(False)])


def _number(path: Path, value: Any, row: int, column: str, line: int | None, *, text: bool) -> float:
    unit = "degrees" if column in GAZE_COLUMNS else "s" if column == TIME_COLUMN else "N·mm"
    if value is None or (text and isinstance(value, str) and not value.strip()):
        raise RequestFileError(path, f"is empty; expected a number ({unit})", row=row, column=column, line=line)
    if text and isinstance(value, str):
        try:
            x = float(value.strip())
        except ValueError:
            raise RequestFileError(path, f"{value!r} is not a number ({unit})", row=row, column=column, line=line) from None
    elif isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise RequestFileError(path, f"{value!r} is not a number ({unit})", row=row, column=column, line=line)
    else:
        x = float(value)
    if not math.isfinite(x):
        raise RequestFileError(path, f"must be finite, got {value!r}", row=row, column=column, line=line)
    if column in GAZE_COLUMNS and abs(x) > MAX_FICK_DEG:
        raise RequestFileError(path, f"{x:g}° is outside ±{MAX_FICK_DEG:g}° ({GAZE_LIMIT_REASON})", row=row, column=column, line=line)
    return x


def _records_to_set(path: Path, columns: list[str], records: list[tuple[int, int | None, dict[str, Any]]],
                    fmt: str, *, text: bool) -> RequestSet:
    if not records:
        raise RequestFileError(path, "has no request rows")
    N = len(records)
    T = np.empty((N, 3))
    gz = np.empty((N, 2)) if GAZE_COLUMNS[0] in columns else None
    labels = [] if LABEL_COLUMN in columns else None
    times = np.empty(N) if TIME_COLUMN in columns else None
    for i, (row, line, rec) in enumerate(records):
        if times is not None:
            times[i] = _number(path, rec.get(TIME_COLUMN), row, TIME_COLUMN, line, text=text)
        for j, c in enumerate(REQUEST_COLUMNS):
            T[i, j] = _number(path, rec.get(c), row, c, line, text=text)
        if gz is not None:
            for j, c in enumerate(GAZE_COLUMNS):
                gz[i, j] = _number(path, rec.get(c), row, c, line, text=text)
        if labels is not None:
            v = rec.get(LABEL_COLUMN)
            labels.append("" if v is None else str(v))
    source = {"kind": "file", "path": str(path), "format": fmt, "sha256": file_sha256(path)}
    return RequestSet(T, gz, None if labels is None else tuple(labels), source, times)


def read_requests(path: str | Path, format: str | None = None) -> RequestSet:
    """Read a request file (format from the extension unless ``format`` ∈ :data:`INPUT_FORMATS`)."""
    p = Path(path)
    fmt = _format_of(p, format)
    if not p.is_file():
        raise RequestFileError(p, "no such file")
    if fmt == "csv":
        return _read_csv(p)
    if fmt == "tsv":
        return _read_csv(p, delimiter="\t", fmt="tsv")
    if fmt == "jsonl":
        return _read_jsonl(p)
    return _read_parquet(p)


#: Field delimiters a request CSV may use: what spreadsheet exports write (Excel's "CSV UTF-8" uses ``,``, its
#: European-locale CSV ``;``, "text (tab-delimited)" a tab). The header line decides which.
CSV_DELIMITERS = (",", ";", "\t", "|")
_DELIMITER_NAMES = {",": "comma", ";": "semicolon", "\t": "tab", "|": "vertical bar"}


def _read_text(p: Path) -> str:
    """The file as text: UTF-8 with or without a byte-order mark (Excel's "CSV UTF-8" writes one)."""
    try:
        return p.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise RequestFileError(p, f"is not UTF-8 text ({exc.reason} at byte {exc.start}); save it as UTF-8 "
                                  "(Excel: \"CSV UTF-8\")") from None


def _sniff_delimiter(p: Path, header_line: str) -> str:
    """The delimiter whose split of the header line gives the most known column names (a comma on a tie);
    a header that no delimiter splits into any known column is refused, naming the delimiters it holds."""
    best, best_known = ",", 0
    for d in CSV_DELIMITERS:
        known = sum(h.strip().strip('"') in _KNOWN for h in header_line.split(d))
        if known > best_known:
            best, best_known = d, known
    if best_known:
        return best
    seen = {_DELIMITER_NAMES[d]: header_line.count(d) for d in CSV_DELIMITERS if d in header_line}
    how = ", ".join(f"{n} ×{k}" for n, k in seen.items()) or "no delimiter"
    raise RequestFileError(p, f"the header line {header_line[:120]!r} does not name the columns "
                              f"{', '.join(REQUEST_COLUMNS)} with any delimiter ({how})",
                           choices=[_DELIMITER_NAMES[d] for d in CSV_DELIMITERS])


def _read_csv(p: Path, delimiter: str | None = None, fmt: str = "csv") -> RequestSet:
    text = _read_text(p)
    first = next((ln for ln in text.splitlines() if ln.strip()), None)
    if first is None:
        raise RequestFileError(p, "is empty (expected a header line with torque_x, torque_y, torque_z)")
    d = delimiter if delimiter is not None else _sniff_delimiter(p, first)
    try:
        rows = list(csv.reader(io.StringIO(text, newline=""), delimiter=d))
    except csv.Error as exc:
        raise RequestFileError(p, f"is not valid CSV ({exc})") from None
    top = next(i for i, cells in enumerate(rows) if any(c.strip() for c in cells))
    header = [h.strip() for h in rows[top]]
    if len(set(header)) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        raise RequestFileError(p, "appears twice in the header", column=dup)
    _check_header(p, header)
    records = []
    r = 0
    for k, cells in enumerate(rows[top + 1:], start=top + 2):
        if not cells or all(not c.strip() for c in cells):
            continue  # blank line
        r += 1
        if len(cells) != len(header):
            raise RequestFileError(p, f"has {len(cells)} fields; the header has {len(header)} "
                                      f"({_DELIMITER_NAMES.get(d, repr(d))}-separated)", row=r, line=k)
        rec = dict(zip(header, cells))
        if d != ",":
            # A semicolon or tab file from a European-locale spreadsheet writes decimal commas (1,5):
            # unambiguous here, since the comma is not the delimiter.
            rec = {c: (v.replace(",", ".") if c != LABEL_COLUMN and v.count(",") == 1 and "." not in v else v)
                   for c, v in rec.items()}
        records.append((r, k, rec))
    return _records_to_set(p, header, records, fmt, text=True)


def _read_jsonl(p: Path) -> RequestSet:
    """JSON Lines: one object a line. The torque keys are required in every row; the optional keys may be
    absent per row (no gaze: primary position, as for a file without gaze columns; no label: ``""``)."""
    lines = _read_text(p).splitlines()
    records: list[tuple[int, int, dict[str, Any]]] = []
    r = 0
    for k, text in enumerate(lines, start=1):
        if not text.strip():
            continue
        r += 1
        try:
            obj = json.loads(text)
        except json.JSONDecodeError as exc:
            raise RequestFileError(p, f"is not valid JSON ({exc.msg} at character {exc.pos + 1})", row=r, line=k) from None
        if not isinstance(obj, dict):
            raise RequestFileError(p, f"must be a JSON object, got {type(obj).__name__}", row=r, line=k)
        for c in obj:
            if c not in _KNOWN:
                raise RequestFileError(p, "unknown column", row=r, column=repr(c), line=k, choices=_KNOWN)
        for c in REQUEST_COLUMNS:
            if c not in obj:
                raise RequestFileError(p, "is missing (required in every row)", row=r, column=c, line=k, choices=_KNOWN)
        have = [c in obj for c in GAZE_COLUMNS]
        if any(have) and not all(have):
            raise RequestFileError(p, "give both gaze keys or neither", row=r, column=GAZE_COLUMNS[have.index(False)], line=k)
        if LABEL_COLUMN in obj and obj[LABEL_COLUMN] is not None and not isinstance(obj[LABEL_COLUMN], str):
            raise RequestFileError(p, "must be a string", row=r, column=LABEL_COLUMN, line=k)
        records.append((r, k, obj))
    columns = [c for c in _KNOWN if any(c in rec for _, _, rec in records)]
    if GAZE_COLUMNS[0] in columns:
        for _, _, rec in records:
            for c in GAZE_COLUMNS:
                rec.setdefault(c, 0.0)
    return _records_to_set(p, columns, records, "jsonl", text=False)


def _read_parquet(p: Path) -> RequestSet:
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(p)
    except (pa.ArrowInvalid, OSError) as exc:
        raise RequestFileError(p, f"is not a readable Parquet file ({exc})") from None
    columns = table.column_names
    if len(set(columns)) != len(columns):
        dup = next(c for c in columns if columns.count(c) > 1)
        raise RequestFileError(p, "appears twice", column=dup)
    _check_header(p, columns)
    for c in columns:
        t = table.schema.field(c).type
        numeric = pa.types.is_integer(t) or pa.types.is_floating(t)
        if c != LABEL_COLUMN and not numeric:
            # Name the first offending row: a value that is not a number or is null.
            values = table.column(c).to_pylist()
            bad = next((i for i, v in enumerate(values) if not isinstance(v, (int, float)) or isinstance(v, bool)), 0)
            raise RequestFileError(p, f"has type {t}, expected numbers; first bad value {values[bad]!r}" if values else
                                   f"has type {t}, expected numbers", row=bad + 1 if values else None, column=c)
        if c == LABEL_COLUMN and not (pa.types.is_string(t) or pa.types.is_large_string(t) or pa.types.is_null(t)):
            raise RequestFileError(p, f"has type {t}, expected text", column=c)
    data = table.to_pydict()
    records = [(i + 1, None, {c: data[c][i] for c in columns}) for i in range(table.num_rows)]
    return _records_to_set(p, columns, records, "parquet", text=False)


# ---------------------------------------------------------------------------------------------- output
def _csv_value(v: Any) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        return repr(float(v))  # shortest round-trip text: the CSV holds the Parquet numbers exactly
    return str(v)


#: ``write_comparison`` reports CSV rows written every this many rows.
CSV_PROGRESS_ROWS = 10_000


def _write_csv(path: Path, columns: dict[str, np.ndarray], names: list[str],
               progress: Callable[[int, int], None] | None = None) -> None:
    n = len(columns[names[0]])
    arrays = [np.asarray(columns[c]) for c in names]
    # One formatter per column, chosen from its dtype (the text _csv_value writes for each cell).
    formats = [repr if a.dtype.kind == "f" else _BOOL_TEXT.__getitem__ if a.dtype.kind == "b"
               else str if a.dtype.kind in "iuU" else _csv_value for a in arrays]
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(names)
        for start in range(0, n, CSV_PROGRESS_ROWS):
            if progress is not None:
                progress(start, n)
            stop = min(n, start + CSV_PROGRESS_ROWS)
            w.writerows(zip(*[list(map(fmt, a[start:stop].tolist())) for fmt, a in zip(formats, arrays)]))
        if progress is not None:
            progress(n, n)


_BOOL_TEXT = {True: "true", False: "false"}


def _library_versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for name in ("numpy", "scipy", "pyarrow", "matplotlib", "dask", "distributed", "qpsolvers", "clarabel", "osqp",
                 "daqp", "quadprog", "cvxpy", "highspy", "rich"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            pass
    return out


def manifest(comparison: Comparison, files: list[str], extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """What is needed to repeat the run: versions, model hash, strategies, request source, execution, timings."""
    from .. import __version__
    import datetime

    m = comparison.model
    d: dict[str, Any] = {
        "schema": "eye-muscle-allocator/compare-manifest/1",
        "package": "eye-muscle-allocator",
        "version": __version__,
        "created_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "libraries": _library_versions(),
        "model": {"name": m.name, "title": m.title, "eye": m.eye, "wrap": m.wrap, "content_hash": m.content_hash},
        "requests": {"count": len(comparison.requests), **comparison.requests.source},
        "strategies": [s.to_dict() for s in comparison.strategies],
        "attainable_set": {"lower_N": comparison.lower.tolist(), "upper_N": comparison.upper.tolist(),
                           "outside": int((~comparison.attainable).sum())},
        "execution": comparison.execution,
        "timings": comparison.timings,
        "files": files,
        "columns": {name: {"unit": unit, "description": doc} for name, unit, doc in comparison.row_schema()},
    }
    if extra:
        d.update(extra)
    return d


def write_comparison(comparison: Comparison, out_dir: str | Path, *, plots: bool = True,
                     manifest_extra: dict[str, Any] | None = None, plot_gaze: Any = None,
                     progress: Callable[[int, int, str], None] | None = None) -> list[Path]:
    """Write ``results.parquet``, ``results.csv``, ``summary.csv``, ``summary.md``, the PNG plots and
    ``manifest.json`` into ``out_dir`` (created if needed). ``plot_gaze``: Fick gaze mapping at which
    ``attainable_set.png`` draws the set (default primary position). ``progress(done, total, what)``:
    rows of ``results.parquet`` (0 before, all after) and of ``results.csv`` (every
    :data:`CSV_PROGRESS_ROWS` rows), then plots drawn of plots to draw. Returns the paths written."""
    import pyarrow.parquet as pq

    from .table import SUMMARY_SCHEMA

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    report = progress if progress is not None else (lambda done, total, what: None)
    n_rows = len(next(iter(comparison.rows.values()))) if comparison.rows else 0
    report(0, n_rows, "writing results.parquet · rows")
    pq.write_table(comparison.to_arrow(), out / "results.parquet")
    report(n_rows, n_rows, "writing results.parquet · rows")
    written.append(out / "results.parquet")
    _write_csv(out / "results.csv", comparison.rows, [c for c, _, _ in comparison.row_schema()],
               progress=lambda done, total: report(done, total, "writing results.csv · rows"))
    written.append(out / "results.csv")
    _write_csv(out / "summary.csv", comparison.summary, [c for c, _, _ in SUMMARY_SCHEMA])
    written.append(out / "summary.csv")
    (out / "summary.md").write_text(comparison.summary_markdown(), encoding="utf-8")
    written.append(out / "summary.md")
    if plots:
        from .plots import write_plots

        written += write_plots(comparison, out, gaze=plot_gaze,
                               progress=None if progress is None else lambda d, t, w: report(d, t, f"plots · {w}"))
    files = [p.name for p in written] + ["manifest.json"]
    (out / "manifest.json").write_text(json.dumps(manifest(comparison, files, manifest_extra), indent=2), encoding="utf-8")
    written.append(out / "manifest.json")
    return written
