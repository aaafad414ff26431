"""The small-problem fast path: one torque at one gaze, in plain Python floats.

For a single request every numpy call costs about a micro-second of fixed overhead, and the batched
engine makes hundreds of them (tables for a shared G, chunk bookkeeping, the vectorised diagnostics).
This module does the strategy-independent part of one request with scalar arithmetic on the n ≈ 6
muscles:

* G(gaze): the formulas of :mod:`._geometry` (wrap on the muscle's sphere or straight line, the
  moment ``(I × P)·r/|I × P|`` or ``(I × P)/|P − I|``, times λ), mm;
* the strategy's own fast path (:meth:`.formulations.Strategy.fast_path`, declared in the strategy's
  module next to its batched solve; shared one-row maths in :mod:`.formulations._one_row`);
* the result by the one builder (:func:`.formulations._results.row_result`: the diagnostics of a
  batch, by the same compiled per-row code).

One code path of truth: whenever a row leaves the easy case — the strategy declines it (an
unattainable torque, a singular piece, constraint rows, another backend…), the gaze is a rotation
vector, the model's wrap mode has no formulas here (its registered class, :mod:`._wraps`, says
``small_path = False``) — the function returns ``None`` and the caller
runs the batched engine, which treats that row exactly as it would in a batch.
``tests/allocator/test_small_path.py`` checks that both paths agree (forces to 1e-12 N, status,
every diagnostic) on seeded hard sets, ``tests/allocator/test_result_paths.py`` every field for every
registered strategy.
"""

from __future__ import annotations

import math
import threading
import time
from typing import Any

import numpy as np

from ._gaze import MAX_FICK_DEG, listing_rotation_tuple, normalise_gaze
from ._model import EyeModel
from ._problem import FLOAT_TORQUE_LIMIT_NMM
from ._result import AllocationResult
from .formulations._base import FastAnswer, Strategy
from .formulations._one_row import FastRequest
from .formulations._results import row_result

__all__ = ["allocate_one", "solve_one", "parse_torque", "parse_gaze"]


class _Geometry:
    """Plain-float copies of a model's wrap geometry (built once per model object)."""

    __slots__ = ("model", "n", "ins", "pul", "r", "r2", "lam", "lam_array", "left")

    def __init__(self, model: EyeModel):
        self.model = model
        self.n = model.n_muscles
        self.ins = [tuple(map(float, p)) for p in np.asarray(model.wrap_insertion)]
        self.pul = [tuple(map(float, p)) for p in np.asarray(model.pulley)]
        self.r = [float(x) for x in np.asarray(model.wrap_radius)]
        self.r2 = [x * x for x in self.r]
        self.lam = [float(x) for x in np.asarray(model.lam)]
        self.lam_array = np.array(self.lam)
        self.lam_array.flags.writeable = False
        self.left = model.eye == "left"


_GEO: dict[int, _Geometry] = {}
_GEO_LOCK = threading.Lock()


def _geometry(model: EyeModel) -> _Geometry:
    g = _GEO.get(id(model))
    if g is None or g.model is not model:
        g = _Geometry(model)
        with _GEO_LOCK:
            if len(_GEO) >= 64:
                _GEO.clear()
            _GEO[id(model)] = g
    return g


def _rotation(gaze: dict[str, Any] | None, left: bool) -> tuple[float, ...] | None:
    if gaze is None:
        return (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    if "horizontal_deg" in gaze:
        return listing_rotation_tuple(gaze["horizontal_deg"], gaze["vertical_deg"], left)
    if "matrix" in gaze:
        return tuple(float(x) for row in gaze["matrix"] for x in row)
    return None  # rotation vectors: the batched path (scipy)


def moment_columns(geo: _Geometry, R: tuple[float, ...]) -> tuple[list[float], list[float], list[float]]:
    """G (3, n) as three lists (x, y, z components, mm): the moment rule of :mod:`._geometry` in plain
    floats, for one gaze.

    Why a copy of the compiled G(gaze) (:mod:`._moment_kernel`): the one-request path works on
    plain-float lists, and for one gaze the compiled kernel plus its array set-up and conversion to
    lists measured 1.2–1.3× this function's time (31–33 µs vs 23–25 µs per call, 6 muscles, same
    run, machine under load 15). ``tests/allocator/test_geometry.py`` compares the two directly."""
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = R
    gx, gy, gz = [], [], []
    for (ix, iy, iz), (px, py, pz), r, rr, lam in zip(geo.ins, geo.pul, geo.r, geo.r2, geo.lam):
        x = r0 * ix + r1 * iy + r2 * iz
        y = r3 * ix + r4 * iy + r5 * iz
        z = r6 * ix + r7 * iy + r8 * iz
        cx, cy, cz = y * pz - z * py, z * px - x * pz, x * py - y * px
        cn = math.sqrt(cx * cx + cy * cy + cz * cz)
        if cn <= 0.0:
            f = 0.0
        elif x * px + y * py + z * pz < rr:
            f = r / cn * lam
        else:
            pl = math.sqrt((px - x) ** 2 + (py - y) ** 2 + (pz - z) ** 2)
            f = (1.0 / pl if pl > 0 else 1.0) * lam
        gx.append(cx * f)
        gy.append(cy * f)
        gz.append(cz * f)
    return gx, gy, gz


def parse_torque(torque: Any) -> tuple[float, float, float] | None:
    """A plain [x, y, z] of finite numbers as floats; None for anything else (the full validation)."""
    if type(torque) not in (list, tuple) or len(torque) != 3:
        if isinstance(torque, np.ndarray) and torque.shape == (3,) and torque.dtype.kind in "fi":
            torque = torque.tolist()
        else:
            return None
    out = []
    for v in torque:
        if isinstance(v, bool) or not isinstance(v, (float, int)):
            return None
        f = float(v)
        if not math.isfinite(f) or abs(f) > FLOAT_TORQUE_LIMIT_NMM:
            return None
        out.append(f)
    return out[0], out[1], out[2]


def parse_gaze(gaze: Any) -> dict[str, Any] | None | bool:
    """The canonical form of :func:`normalise_gaze` for the common cases, without numpy; ``False``
    when the full validation should run (it also raises the errors)."""
    if gaze is None:
        return None
    if type(gaze) is dict and len(gaze) <= 2 and gaze.keys() <= {"horizontal_deg", "vertical_deg"} and gaze:
        h, v = gaze.get("horizontal_deg", 0.0), gaze.get("vertical_deg", 0.0)
        if (isinstance(h, (float, int)) and isinstance(v, (float, int)) and not isinstance(h, bool)
                and not isinstance(v, bool)):
            h, v = float(h), float(v)
            if abs(h) <= MAX_FICK_DEG and abs(v) <= MAX_FICK_DEG:  # NaN fails both: full validation
                return {"horizontal_deg": h, "vertical_deg": v}
        return False
    if hasattr(gaze, "to_dict") or isinstance(gaze, dict):
        try:
            return normalise_gaze(gaze)
        except Exception:  # noqa: BLE001 - the full path raises the typed error
            return False
    return False


def solve_one(strategy: Strategy, scalars: dict[str, Any], model: EyeModel, T: tuple[float, float, float],
              gaze: dict[str, Any] | None) -> tuple[FastRequest, FastAnswer, float] | None:
    """One request through the strategy's fast path: (request, answer, elapsed s), or None when
    the batched engine must answer it. ``gaze``: :func:`parse_gaze`'s canonical form."""
    if not model.wrap_geometry.small_path or not strategy.has_fast_path():
        return None  # G's formulas here are the centred sphere's (WrapGeometry.small_path), not other wraps'
    geo = _geometry(model)
    R = _rotation(gaze, geo.left)
    if R is None:
        return None
    t0 = time.perf_counter()
    gx, gy, gz = moment_columns(geo, R)
    request = FastRequest(gx, gy, gz, T, model.muscles)
    answer = strategy.fast_path(request, scalars)
    if answer is None:
        return None
    return request, answer, time.perf_counter() - t0


def allocate_one(strategy: Strategy, scalars: dict[str, Any], model: EyeModel, T: tuple[float, float, float],
                 gaze: dict[str, Any] | None) -> AllocationResult | None:
    """One request through the fast path, or None when the batched engine must answer it."""
    out = solve_one(strategy, scalars, model, T, gaze)
    if out is None:
        return None
    request, answer, elapsed = out
    return row_result(strategy, model, scalars, request, answer, gaze, elapsed)
