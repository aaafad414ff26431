"""OpenSim storage files (``.sto``, ``.mot``): read coordinates as gazes, write results.

Format (OpenSim 3.x and 4.x): a header of lines — a name, then ``key=value`` lines such as ``version=1``,
``nRows``, ``nColumns``, ``inDegrees=yes|no`` — closed by ``endheader``; then one line of column labels
(``time`` first) and the rows, tab- or space-separated. Coordinate columns are angles in degrees when
``inDegrees=yes`` (OpenSim's default for motions), else radians; 4.x labels may be state paths such as
``/jointset/Right_Eye_Joint/r_eye_add_abd/value``.

Written files use OpenSim's SI units: time in s, activations dimensionless in [0, 1] (columns
``<muscle>.activation``, muscle named as in the ``.osim`` when the model came from one), forces in N
(columns ``<muscle>``), torques in N·m; ``inDegrees=no``.
"""

from __future__ import annotations

import math

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._errors import GazeError, OptionError

__all__ = ["Motion", "Storage", "read_motion", "read_storage", "simulation_storage", "write_storage"]


@dataclass(frozen=True, eq=False)
class Storage:
    """A storage file's ``name``, ``header`` (key → value strings), column ``labels`` (``time`` first)
    and ``data`` (rows, columns)."""

    name: str
    header: Mapping[str, str]
    labels: tuple[str, ...]
    data: np.ndarray

    @property
    def in_degrees(self) -> bool:
        return self.header.get("inDegrees", "no").strip().lower() in ("yes", "true", "1")

    @property
    def times(self) -> np.ndarray:
        return self.data[:, 0]

    def column(self, name: str) -> np.ndarray:
        """A column by label, or by coordinate name for a 4.x state path ``…/<name>/value``."""
        for k, lab in enumerate(self.labels):
            if lab == name or lab.endswith(f"/{name}/value") or lab.endswith(f"/{name}"):
                return self.data[:, k]
        raise GazeError("motion", f"no column for {name!r}", choices=self.labels[1:])


def read_storage(path: str | Path) -> Storage:
    """Parse an OpenSim ``.sto``/``.mot`` file (module docstring)."""
    p = Path(path)
    try:
        lines = p.read_text().splitlines()
    except FileNotFoundError:
        raise OptionError("motion", f"no such file: {p}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise OptionError("motion", f"cannot read {p}: {exc}") from None
    try:
        end = next(k for k, ln in enumerate(lines) if ln.strip().lower() == "endheader")
    except StopIteration:
        raise OptionError("motion", f"{p.name} has no 'endheader' line: not an OpenSim storage file") from None
    header: dict[str, str] = {}
    name = lines[0].strip() if end > 0 and "=" not in lines[0] else p.stem
    for ln in lines[:end]:
        key, sep, val = ln.partition("=")
        if sep:
            header[key.strip()] = val.strip()
    body = [ln for ln in lines[end + 1:] if ln.strip()]
    if not body:
        raise OptionError("motion", f"{p.name} has no column labels after 'endheader'")
    labels = tuple(body[0].split("\t") if "\t" in body[0] else body[0].split())
    labels = tuple(lab.strip() for lab in labels)
    if labels[0].lower() != "time":
        raise OptionError("motion", f"{p.name}: the first column must be 'time', got {labels[0]!r}")
    seen: dict[str, int] = {}
    for k, lab in enumerate(labels):
        if lab in seen:
            raise OptionError("motion", f"{p.name}: column {lab!r} appears twice (columns {seen[lab] + 1} and {k + 1}); "
                                        "which one is meant is ambiguous")
        seen[lab] = k
    try:
        rows = [[float(x) for x in ln.split()] for ln in body[1:]]
    except ValueError as exc:
        raise OptionError("motion", f"{p.name}: a data row is not numbers ({exc})") from None
    bad = [k for k, r in enumerate(rows) if len(r) != len(labels)]
    if bad:
        raise OptionError("motion", f"{p.name}: row {bad[0] + 1} has {len(rows[bad[0]])} values for {len(labels)} columns")
    data = np.array(rows, dtype=float).reshape(len(rows), len(labels))
    if not np.isfinite(data).all():
        raise OptionError("motion", f"{p.name}: values must be finite")
    return Storage(name, header, labels, data)


#: Largest coordinate a motion may hold, rad (90°; the oculomotor range is about ±50°): beyond it the
#: file's unit is wrong (degrees read as radians), not the eye.
MAX_EYE_ROTATION_RAD = math.pi / 2


@dataclass(frozen=True, eq=False)
class Motion:
    """Eye-joint coordinates from a storage file as globe rotations: ``times_s`` (N,), ``q_rad`` (N, 3)
    in the joint's coordinate order, ``rotations`` (N, 3, 3) head frame (globe → head)."""

    source: str
    coordinates: tuple[str, ...]
    times_s: np.ndarray
    q_rad: np.ndarray
    rotations: np.ndarray
    eye: str = "right"

    def gazes(self) -> list[dict[str, Any]]:
        """One ``{"matrix": ...}`` gaze per row (any API taking a gaze or a sequence of gazes)."""
        return [{"matrix": r.tolist()} for r in self.rotations]

    def nearest_row(self, time_s: float) -> int:
        """The index of the row nearest ``time_s`` (s). A time outside the recording — before its first row
        or after its last by more than half the median sample interval — is refused (:class:`OptionError`
        naming the time span), never answered silently with the first or last row."""
        t = float(time_s)
        h = 0.5 * float(np.median(np.diff(self.times_s))) if self.times_s.size > 1 else 0.0
        lo, hi = float(self.times_s[0]), float(self.times_s[-1])
        if not (math.isfinite(t) and lo - h <= t <= hi + h):
            raise OptionError("time", f"{t:g} s is outside the motion {Path(self.source).name} "
                                      f"({lo:g} to {hi:g} s, {self.times_s.size} rows)")
        return int(np.argmin(np.abs(self.times_s - t)))

    def at(self, time_s: float) -> dict[str, Any]:
        """The gaze of the row nearest ``time_s`` (s; within the motion's time span, :meth:`nearest_row`)."""
        return {"matrix": self.rotations[self.nearest_row(time_s)].tolist()}

    def trajectory(self, dt_s: float = 1e-3, interpolation: str = "pchip") -> Any:
        """A :class:`allocator.dynamics.trajectories.Trajectory` through these orientations, steps of ``dt_s``
        (s), interpolated as :func:`allocator.dynamics.trajectories.gaze_profile` does: ``"pchip"`` (default;
        shape-preserving, at rest at the first and last row) or ``"spline"`` (scipy's C² rotation spline)."""
        from ..dynamics.trajectories import gaze_profile

        return gaze_profile(self.times_s, self.rotations, dt_s=dt_s, eye=self.eye, name=Path(self.source).stem,
                            interpolation=interpolation)


def read_motion(path: str | Path, model: Any) -> Motion:
    """Read the eye joint's coordinates of ``model`` (an :class:`~allocator.EyeModel` with a ``joint``:
    from :meth:`~allocator.EyeModel.from_osim` or the bundled ``upat``) from a ``.mot``/``.sto`` file.
    Every coordinate of the joint must have a column; ``inDegrees`` is honoured; rotations follow the
    joint's order (:class:`EyeJoint`)."""
    joint = getattr(model, "joint", None)
    if joint is None:
        raise OptionError("model", "has no OpenSim eye joint (read it with EyeModel.from_osim or use model 'upat')")
    st = read_storage(path)
    q = np.column_stack([st.column(c) for c in joint.coordinates])
    if st.in_degrees:
        q = np.radians(q)
    big = np.abs(q).max(axis=0) if q.size else np.zeros(len(joint.coordinates))
    for c, v in zip(joint.coordinates, big):
        if v > MAX_EYE_ROTATION_RAD:
            unit = "degrees (inDegrees=yes)" if st.in_degrees else "radians (inDegrees=no, or no inDegrees line)"
            raise GazeError(f"motion.{c}", f"reaches {v:.4g} rad ({np.degrees(v):.4g}°) in {Path(path).name}, read as "
                                           f"{unit}; an eye rotates less than {MAX_EYE_ROTATION_RAD:.4g} rad (90°): "
                                           "check the file's inDegrees header")
    if np.any(np.diff(st.times) <= 0):
        raise GazeError("motion.time", "must be strictly increasing (s)")
    return Motion(str(path), joint.coordinates, st.times.copy(), q, joint.rotations(q), model.eye)


def _fmt(v: float) -> str:
    return repr(float(v)) if np.isfinite(v) else "NaN"


def write_storage(path: str | Path, times_s: Any, columns: Mapping[str, Any], *, name: str = "eye-muscle-allocator",
                  in_degrees: bool = False, extra_header: Mapping[str, str] | None = None) -> Path:
    """Write an OpenSim storage file: ``time`` then ``columns`` (label → (N,) values, SI units)."""
    t = np.asarray(times_s, dtype=float)
    cols = {k: np.asarray(v, dtype=float) for k, v in columns.items()}
    for k, v in cols.items():
        if v.shape != t.shape:
            raise OptionError("columns", f"column {k!r} has shape {v.shape}, time has {t.shape}")
    p = Path(path)
    head = [name, "version=1", f"nRows={t.size}", f"nColumns={len(cols) + 1}",
            f"inDegrees={'yes' if in_degrees else 'no'}", "DataType=double"]
    head += [f"{k}={v}" for k, v in (extra_header or {}).items()]
    lines = head + ["endheader", "\t".join(["time", *cols])]
    data = np.column_stack([t, *cols.values()]) if cols else t[:, None]
    # repr of a Python float is _fmt's text for a finite value; rows with NaN/inf take _fmt (several times
    # faster on the long files a recording writes, same bytes).
    finite = np.isfinite(data).all(axis=1).tolist()
    lines += ["\t".join(map(repr, row)) if ok else "\t".join(_fmt(x) for x in row)
              for row, ok in zip(data.tolist(), finite)]
    p.write_text("\n".join(lines) + "\n")
    return p


def _osim_names(model: Any, muscles: Sequence[str]) -> list[str]:
    joint = getattr(model, "joint", None)
    names = dict(joint.muscle_names) if joint is not None else {}
    return [names.get(m, m) for m in muscles]


def simulation_storage(result: Any, model: Any, path: str | Path, *, what: str = "activations") -> Path:
    """Write a :class:`allocator.dynamics.SimulationResult` as ``.sto``: ``what="activations"`` (columns
    ``<muscle>.activation`` = active tension / maximum isometric force, one row per step at its start
    time), ``"forces"`` (columns ``<muscle>``, total tension in N) or ``"both"``."""
    if what not in ("activations", "forces", "both"):
        raise OptionError("what", f"unknown storage content {what!r}", choices=("activations", "forces", "both"))
    names = _osim_names(model, result.muscles)
    t = np.asarray(result.times)[:-1]
    cols: dict[str, np.ndarray] = {}
    if what in ("activations", "both"):
        act = np.asarray(result.active_tensions_N) / np.asarray(model.max_force)[None, :]
        cols.update({f"{n}.activation": act[:, i] for i, n in enumerate(names)})
    if what in ("forces", "both"):
        ten = np.asarray(result.tensions_N)
        cols.update({n: ten[:, i] for i, n in enumerate(names)})
    return write_storage(path, t, cols, name=f"eye-muscle-allocator simulate {result.strategy}",
                         extra_header={"model": str(result.model), "strategy": str(result.strategy)})
