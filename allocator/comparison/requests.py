"""A set of torque requests to compare strategies on: torques, optional gazes, labels, provenance."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._errors import GazeError, TorqueError
from .._gaze import MAX_FICK_DEG
from .._limits import GAZE_LIMIT_REASON
from .._problem import as_torques

__all__ = ["RequestSet", "as_request_set", "REQUEST_COLUMNS", "GAZE_COLUMNS", "LABEL_COLUMN", "TIME_COLUMN"]

#: Required input columns: the requested torque, N·mm, head frame (+x elevation, +y extorsion,
#: +z adduction for a right eye).
REQUEST_COLUMNS = ("torque_x", "torque_y", "torque_z")
#: Optional input columns (both or neither): Fick gaze in degrees, + adduction / + elevation, Listing torsion.
GAZE_COLUMNS = ("gaze_horizontal_deg", "gaze_vertical_deg")
#: Optional free-text name of a request (e.g. the primitive motion).
LABEL_COLUMN = "label"
#: Optional input column: the sample's time, s (a time series: ``eye-alloc compare --temporal``).
TIME_COLUMN = "time_s"


@dataclass(frozen=True, eq=False)
class RequestSet:
    """N torque requests.

    ``torques`` (N, 3) N·mm in the head frame; ``gazes`` (N, 2) Fick ``[horizontal_deg, vertical_deg]``
    (+ adduction, + elevation; torsion by Listing's law) or ``None`` for primary position; ``labels`` N
    strings (``""`` when unnamed); ``source`` records where the requests came from (suite and
    parameters, or file path, format and SHA-256) for the run manifest.
    """

    torques: np.ndarray
    gazes: np.ndarray | None = None
    labels: tuple[str, ...] | None = None
    source: dict[str, Any] = field(default_factory=dict)
    #: (N,) s, the samples' times when the requests are a time series (a request file's ``time_s``
    #: column), else None; their order is checked where a sequence uses them.
    times_s: np.ndarray | None = None

    def __post_init__(self) -> None:
        t = as_torques(self.torques, "requests.torques")
        object.__setattr__(self, "torques", t)
        if self.gazes is not None:
            g = np.asarray(self.gazes, dtype=float)
            if g.shape != (t.shape[0], 2):
                raise GazeError("requests.gazes", f"must have shape ({t.shape[0]}, 2) [horizontal_deg, vertical_deg], got {g.shape}")
            if not np.all(np.isfinite(g)):
                raise GazeError(f"requests.gazes[{int(np.argwhere(~np.isfinite(g))[0, 0])}]", "must be finite numbers")
            if np.any(np.abs(g) > MAX_FICK_DEG):
                raise GazeError(f"requests.gazes[{int(np.argwhere(np.abs(g) > MAX_FICK_DEG)[0, 0])}]",
                                f"must lie within ±{MAX_FICK_DEG:g} degrees ({GAZE_LIMIT_REASON})")
            object.__setattr__(self, "gazes", g)
        if self.labels is not None:
            if len(self.labels) != t.shape[0]:
                raise TorqueError("requests.labels", f"must have one label per request ({t.shape[0]}), got {len(self.labels)}")
            object.__setattr__(self, "labels", tuple(str(x) for x in self.labels))
        if self.times_s is not None:
            ts = np.asarray(self.times_s, dtype=float)
            if ts.shape != (t.shape[0],):
                raise TorqueError("requests.times_s", f"must have one time per request ({t.shape[0]}), got shape {ts.shape}")
            if not np.all(np.isfinite(ts)):
                raise TorqueError(f"requests.times_s[{int(np.argwhere(~np.isfinite(ts))[0, 0])}]", "must be finite (s)")
            object.__setattr__(self, "times_s", ts)
        for a in (self.torques, self.gazes, self.times_s):
            if isinstance(a, np.ndarray):
                a.setflags(write=False)

    def __len__(self) -> int:
        return int(self.torques.shape[0])

    @property
    def gaze_array(self) -> np.ndarray:
        """(N, 2) degrees, zeros (primary position) where no gaze was given."""
        return np.zeros((len(self), 2)) if self.gazes is None else self.gazes

    @property
    def label_list(self) -> tuple[str, ...]:
        return self.labels if self.labels is not None else ("",) * len(self)

    def gaze_argument(self) -> Any:
        """The ``gazes`` argument for :func:`allocator.allocate_batch`: ``None`` when every request is in
        primary position, one mapping when all share a gaze (one G for the batch), else the (N, 2) array."""
        return gaze_argument(self.gazes)

    def select(self, index: np.ndarray) -> tuple[np.ndarray, Any]:
        """(torques, gazes argument) of the rows ``index``, with the gaze form chosen for the whole set
        (so that a partition computes exactly what the whole batch computes)."""
        g = self.gaze_argument()
        return self.torques[index], (g[index] if isinstance(g, np.ndarray) else g)


def gaze_argument(gazes: np.ndarray | None) -> Any:
    if gazes is None or not np.any(gazes):
        return None
    if np.all(gazes == gazes[0]):
        return {"horizontal_deg": float(gazes[0, 0]), "vertical_deg": float(gazes[0, 1])}
    return gazes


def as_request_set(requests: Any) -> RequestSet:
    """Accept a :class:`RequestSet`, an (N, 3) torque array (N·mm), or a column mapping (``torque_x``,
    ``torque_y``, ``torque_z``, optional ``gaze_horizontal_deg``/``gaze_vertical_deg`` and ``label``; a
    :class:`pyarrow.Table` works through ``to_pydict``)."""
    if isinstance(requests, RequestSet):
        return requests
    if hasattr(requests, "to_pydict"):
        requests = requests.to_pydict()
    if isinstance(requests, Mapping):
        missing = [c for c in REQUEST_COLUMNS if c not in requests]
        if missing:
            raise TorqueError(f"requests.{missing[0]}", f"is required (columns: {', '.join(REQUEST_COLUMNS)})")
        torques = np.column_stack([np.asarray(requests[c], dtype=float) for c in REQUEST_COLUMNS])
        have = [c in requests for c in GAZE_COLUMNS]
        if any(have) and not all(have):
            raise GazeError(f"requests.{GAZE_COLUMNS[have.index(False)]}", "give both gaze columns or neither")
        gazes = np.column_stack([np.asarray(requests[c], dtype=float) for c in GAZE_COLUMNS]) if all(have) else None
        labels = requests.get(LABEL_COLUMN)
        return RequestSet(torques, gazes, None if labels is None else tuple(labels), {"kind": "mapping"})
    if isinstance(requests, (np.ndarray, Sequence)) and not isinstance(requests, (str, bytes)):
        return RequestSet(as_torques(requests, "requests"), None, None, {"kind": "array"})
    raise TorqueError("requests", "must be a RequestSet, an (N, 3) torque array (N·mm) or a mapping of columns")
