"""An allocation problem: torques with their moment matrices, built once and handed to a strategy."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._errors import GazeError, TorqueError
from ._gaze import gaze_rotations, normalise_gaze
from ._model import EyeModel

__all__ = ["AllocationProblem", "GazeArray", "build_problem", "as_torques", "FLOAT_TORQUE_LIMIT_NMM"]

#: Largest accepted torque component, N·mm: a million million times the strongest attainable torque
#: of a human eye (≈ 100 N·mm), and far below where squares of torques overflow (≈ 1e154). Beyond it
#: no answer differs (the torque is unattainable in its direction), and floating point cannot
#: compute residuals, so validation refuses it and says so. (The library's floating-point limit; the
#: HTTP API accepts a far smaller range, ``service.schemas.common.REQUEST_TORQUE_LIMIT_NMM``.)
FLOAT_TORQUE_LIMIT_NMM = 1e12


def reject_non_real(value: Any, field: str, error: type) -> None:
    """Raise ``error(field, …)`` for arrays of booleans, complex numbers, dates or times (numpy would
    silently turn them into numbers: True → 1, 1+2j → 1, a date → days since 1970)."""
    kind = getattr(getattr(value, "dtype", None), "kind", None)
    if kind is None and isinstance(value, (list, tuple)) and value:
        probe = value
        while isinstance(probe, (list, tuple)) and probe:
            probe = probe[0]
        if isinstance(probe, (dict, type(None))) or (isinstance(probe, (int, float)) and not isinstance(probe, bool)):
            return  # the common cases, judged by their first entry: no second conversion of a long list
        kind = "b" if isinstance(probe, (bool, np.bool_)) else "c" if isinstance(probe, (complex, np.complexfloating)) \
            else "M" if isinstance(probe, np.datetime64) else None
        if kind is None:
            try:
                kind = np.asarray(value).dtype.kind
            except (TypeError, ValueError):
                return  # ragged or odd input: the conversion below names it
    names = {"b": "booleans", "c": "complex numbers", "M": "dates", "m": "time spans", "U": "strings", "S": "bytes"}
    if kind in names:
        raise error(field, f"must be real numbers, got {names[kind]}")


@dataclass(frozen=True, eq=False)
class AllocationProblem:
    """N torque requests (N·mm, head frame) with G of shape (N, 3, n), or (1, 3, n) when shared."""

    model: EyeModel
    torques: np.ndarray
    G: np.ndarray
    gazes: Sequence[dict[str, Any] | None] | None

    @property
    def n_requests(self) -> int:
        return int(self.torques.shape[0])

    @property
    def shared_G(self) -> bool:
        return self.G.shape[0] == 1


class GazeArray(Sequence):
    """Per-row gazes given as an array — (N, 2) Fick ``[horizontal_deg, vertical_deg]`` or (N, 3, 3)
    rotation matrices — presented as a sequence of gaze mappings built only when a row is read
    (a batch of a million rows need not hold a million dictionaries)."""

    def __init__(self, arr: np.ndarray):
        self._arr = np.array(arr, dtype=float)  # a copy: the caller's array stays writable
        self._arr.setflags(write=False)

    def __len__(self) -> int:
        return int(self._arr.shape[0])

    def __getitem__(self, i):  # type: ignore[override]
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(len(self)))]
        row = self._arr[i]
        if row.ndim == 1:
            return {"horizontal_deg": float(row[0]), "vertical_deg": float(row[1])}
        return {"matrix": row.tolist()}

    @property
    def array(self) -> np.ndarray:
        return self._arr


def as_torques(torques: Any, field: str = "torques") -> np.ndarray:
    """Validate torques: shape (3,) or (N, 3), finite numbers, N ≥ 1. Returns (N, 3) float64."""
    if isinstance(torques, (str, bytes)) or torques is None:
        raise TorqueError(field, "must be [x, y, z] numbers (N·mm) or an (N, 3) array")
    reject_non_real(torques, field, TorqueError)
    try:
        arr = np.array(torques, dtype=float)
    except (TypeError, ValueError):
        raise TorqueError(field, "must be numbers: [x, y, z] (N·mm) or an (N, 3) array") from None
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise TorqueError(field, f"must have shape (3,) or (N, 3), got {np.shape(torques)}")
    if arr.shape[0] == 0:
        raise TorqueError(field, "is empty: give at least one torque")
    if not np.all(np.isfinite(arr)):
        bad = int(np.argwhere(~np.isfinite(arr))[0, 0])
        raise TorqueError(f"{field}[{bad}]", "must be finite numbers (no NaN or infinity)")
    big = np.abs(arr) > FLOAT_TORQUE_LIMIT_NMM
    if big.any():
        bad = int(np.argwhere(big)[0, 0])
        raise TorqueError(f"{field}[{bad}]", f"has a component of magnitude {np.abs(arr[bad]).max():.3g} N·mm; "
                          f"the limit is {FLOAT_TORQUE_LIMIT_NMM:g} N·mm (beyond it residuals cannot be computed in floating point)")
    return arr


def build_problem(model: EyeModel, torques: Any, gazes: Any = None, *, field: str = "torques") -> AllocationProblem:
    """Validate inputs and compute G once per distinct gaze (a single G when all rows share one)."""
    t = as_torques(torques, field)
    if gazes is not None and not isinstance(gazes, dict):
        reject_non_real(gazes, "gazes" if field == "torques" else "gaze", GazeError)
    rot, batched = gaze_rotations(gazes, model.eye, "gazes" if field == "torques" else "gaze")
    if batched and rot.shape[0] != t.shape[0]:
        raise GazeError("gazes", f"has {rot.shape[0]} entries for {t.shape[0]} torques; give one gaze per torque or one for all")
    G = model.moment_matrix_at(rot)
    if gazes is None:
        glist = None
    elif batched and isinstance(gazes, (list, tuple)) and all(isinstance(g, dict) or g is None for g in gazes):
        glist = tuple(normalise_gaze(g) for g in gazes)
    elif batched:
        glist = GazeArray(np.asarray(gazes, dtype=float))
    else:
        glist = (normalise_gaze(gazes),)
    return AllocationProblem(model=model, torques=t, G=G, gazes=glist)
