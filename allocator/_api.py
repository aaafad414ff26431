"""The public entry points: allocate one torque or a batch, list strategies, parse strategy specs."""

from __future__ import annotations

import copy
import json
import threading
from collections import OrderedDict
from typing import Any

import numpy as np

from ._errors import ModelError, OptionError, TorqueError
from ._model import EyeModel
from ._problem import GazeArray, as_torques, build_problem
from ._result import AllocationResult, BatchResult
from ._small import allocate_one, parse_gaze, parse_torque, solve_one
from .formulations import DEFAULT_STRATEGY, STRATEGIES, Strategy, make_strategy
from .formulations._results import batch_of_answers
from .formulations._qp_backends import DEFAULT_BACKEND, available_backends

__all__ = ["allocate", "allocate_batch", "strategies", "resolve_model", "parse_strategy_spec", "backends"]


def resolve_model(model: EyeModel | str | None, eye: str | None = None) -> EyeModel:
    """``None`` → the default model; a string → a bundled model by name; an :class:`EyeModel` as is.
    ``eye`` (``"right"``/``"left"``) mirrors the model when it is for the other eye.

    Bundled models and mirrored copies are cached (models are immutable), so repeated calls return
    the same object — which is what lets the resolved-options cache below hit."""
    if model is None or isinstance(model, str):
        if eye is not None and eye not in ("right", "left"):
            raise ModelError("eye", f"unknown eye {eye!r}", choices=("right", "left"))
        name = "miller_demer" if model is None else model
        base = EyeModel.named(name)
        return base if eye is None or eye == base.eye else EyeModel.named(name, eye=eye)
    if not isinstance(model, EyeModel):
        raise ModelError("model", f"must be a model name or an EyeModel, got {type(model).__name__}")
    if eye is not None and eye != model.eye:
        if eye not in ("right", "left"):
            raise ModelError("eye", f"unknown eye {eye!r}", choices=("right", "left"))
        return _mirrored(model)
    return model


_MIRRORED: OrderedDict[int, tuple[EyeModel, EyeModel]] = OrderedDict()
_RESOLVED: OrderedDict[tuple, tuple[EyeModel, Strategy, dict[str, Any], dict[str, Any]]] = OrderedDict()
_CACHE_LOCK = threading.Lock()
_CACHE_SIZE = 128


def _mirrored(model: EyeModel) -> EyeModel:
    hit = _MIRRORED.get(id(model))
    if hit is not None and hit[0] is model:
        return hit[1]
    m = model.mirrored()
    with _CACHE_LOCK:
        _MIRRORED[id(model)] = (model, m)
        while len(_MIRRORED) > _CACHE_SIZE:
            _MIRRORED.popitem(last=False)
    return m


def _freeze(v: Any) -> Any:
    """A hashable, type-exact key for an option value (``1``, ``1.0`` and ``True`` differ, since the
    result echoes the options as given); TypeError for values it does not know."""
    if v is None or isinstance(v, (str, bool, int, float)):
        return (type(v).__name__, v)
    if isinstance(v, dict):
        return ("dict", tuple((_freeze(k), _freeze(x)) for k, x in v.items()))
    if isinstance(v, (list, tuple)):
        return (type(v).__name__, tuple(_freeze(x) for x in v))
    if isinstance(v, np.ndarray):
        return ("ndarray", v.dtype.str, v.shape, v.tobytes())
    if isinstance(v, np.generic):
        return (type(v).__name__, v.item())
    raise TypeError(type(v).__name__)


def _resolved(name: str, options: dict[str, Any], model: EyeModel) -> tuple[Strategy, dict[str, Any], dict[str, Any]]:
    """(strategy, resolved options, their scalar form for the fast path) for a model object.

    Cached per (strategy, options, model object): resolution validates every option against the
    model (muscle names, bounds) and costs tens of micro-seconds, a request stream repeats it. Only
    successful resolutions are cached (errors are raised every time), and only for the project's own
    backend (a third-party backend's resolution depends on what is installed); the cached options
    are a deep copy, so a caller mutating its own dictionary afterwards cannot change them; the
    resolved arrays are read-only."""
    try:
        key = (name, _freeze(options) if options else (), id(model))
    except TypeError:
        key = None
    if key is not None:
        hit = _RESOLVED.get(key)
        if hit is not None and hit[0] is model:
            return hit[1], hit[2], hit[3]
    strat = make_strategy(name, copy.deepcopy(options) if key is not None else options)
    resolved = strat.resolve(model)
    for v in resolved.values():
        if isinstance(v, np.ndarray):
            v.setflags(write=False)
    scalars = strat.fast_scalars(resolved)
    # A third-party backend's resolution also depends on what is installed (checked on every call);
    # those calls cost milli-seconds per row anyway, so they are not cached.
    if resolved.get("backend", DEFAULT_BACKEND) != DEFAULT_BACKEND:
        key = None
    if key is not None:
        with _CACHE_LOCK:
            _RESOLVED[key] = (model, strat, resolved, scalars)
            while len(_RESOLVED) > _CACHE_SIZE:
                _RESOLVED.popitem(last=False)
    return strat, resolved, scalars


def allocate(
    torque: Any,
    *,
    strategy: str = DEFAULT_STRATEGY,
    model: EyeModel | str | None = None,
    gaze: Any = None,
    eye: str | None = None,
    **options: Any,
) -> AllocationResult:
    """Allocate one torque ``[x, y, z]`` (N·mm, head frame) to the model's muscles.

    ``gaze``: ``None`` (primary position), ``{"horizontal_deg", "vertical_deg"}`` (Fick, Listing's law),
    ``{"rotation_vector_deg"}`` or ``{"matrix"}``. ``options`` are the strategy's (see :func:`strategies`).

    A single request takes the small-problem fast path (:mod:`._small`, plain floats) when it can;
    rows that path does not handle (unattainable torques, singular pieces, constraint rows, …) go
    through the batched engine, and both return the same result.
    """
    T = parse_torque(torque)
    if T is None:
        t = as_torques(torque, "torque")
        if t.shape[0] != 1 or (hasattr(torque, "__len__") and len(torque) != 3):
            raise TorqueError("torque", "must be one torque [x, y, z]; use allocate_batch for many")
    if isinstance(gaze, (list, tuple)):
        raise OptionError("gaze", "must be one gaze mapping; use allocate_batch with gazes=... for many")
    m = resolve_model(model, eye)
    strat, resolved, scalars = _resolved(strategy, options, m)
    if T is not None:
        out = _fast(strat, scalars, m, T, gaze)
        if out is not None:
            return out
        t = np.array([T])
    problem = build_problem(m, t, gaze, field="torque")
    return strat.run(problem, resolved).row(0)


def allocate_batch(
    torques: Any,
    *,
    strategy: str = DEFAULT_STRATEGY,
    model: EyeModel | str | None = None,
    gazes: Any = None,
    eye: str | None = None,
    **options: Any,
) -> BatchResult:
    """Allocate N torques (N, 3) N·mm in one vectorised call.

    ``gazes``: ``None`` or one gaze mapping for all rows, a sequence of N gaze mappings, an (N, 2) array
    of Fick ``[horizontal_deg, vertical_deg]``, or (N, 3, 3) rotation matrices.
    """
    m = resolve_model(model, eye)
    strat, resolved, scalars = _resolved(strategy, options, m)
    if strat.has_fast_path():
        small = _small_batch(strat, resolved, scalars, m, torques, gazes)
        if small is not None:
            return small
    problem = build_problem(m, torques, gazes)
    return strat.run(problem, resolved)


#: Batches of at most this many rows try the small-problem fast path row by row first (every row
#: must take it, else the whole batch goes to the batched engine: one answer per batch, one path).
SMALL_BATCH = 16


def _small_batch(strat: Strategy, resolved: dict[str, Any], scalars: dict[str, Any], model: EyeModel, torques: Any,
                 gazes: Any) -> BatchResult | None:
    """A small batch through the strategy's fast path row by row, built into a :class:`BatchResult`
    by the one builder (:func:`.formulations._results.batch_of_answers`, as the batched engine's);
    None (the batched engine) for anything else, including every input that needs the full
    validation and its errors."""
    if not isinstance(torques, (list, tuple, np.ndarray)) or not 0 < len(torques) <= SMALL_BATCH:
        return None
    rows = [parse_torque(t) for t in torques]
    if any(r is None for r in rows):
        return None
    N = len(rows)
    shared = gazes is None or isinstance(gazes, dict)
    if shared:
        g = parse_gaze(gazes)
        if g is False:
            return None
        per_row, glist = [g] * N, (None if gazes is None else (g,))
    elif isinstance(gazes, np.ndarray):
        if gazes.shape != (N, 2) or gazes.dtype.kind not in "fi":
            return None
        per_row = [parse_gaze({"horizontal_deg": float(h), "vertical_deg": float(v)}) for h, v in gazes.tolist()]
        glist = GazeArray(gazes)
    elif isinstance(gazes, (list, tuple)) and len(gazes) == N and all(isinstance(x, dict) or x is None for x in gazes):
        per_row = [parse_gaze(x) for x in gazes]
        glist = tuple(per_row)
    else:
        return None
    if any(x is False for x in per_row):
        return None
    requests, answers, elapsed = [], [], 0.0
    for t, g in zip(rows, per_row):
        out = solve_one(strat, scalars, model, t, g)
        if out is None:
            return None
        requests.append(out[0])
        answers.append(out[1])
        elapsed += out[2]
    return batch_of_answers(strat, model, resolved, scalars, requests, answers, glist, shared, elapsed)


def strategies() -> list[dict[str, Any]]:
    """Every strategy with its description and options (name, type, default, unit, meaning; the
    choices of a ``backend`` option are those installed on this machine, as each strategy says)."""
    return [cls.describe() for cls in STRATEGIES.values()]


def backends() -> tuple[str, ...]:
    """Backends of the bounded QP (the ``backend`` option of the QP strategies) available on this
    machine, default first (the alias ``active_set`` of ``dual_newton`` is accepted as an option
    value but not listed)."""
    return available_backends()


def _parse_value(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        pass
    if "," in text:
        return [_parse_value(p) for p in text.split(",")]
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    return text


def parse_strategy_spec(spec: str) -> tuple[str, dict[str, Any]]:
    """``"name"`` or ``"name:key=value,key=value"`` → (name, options).

    Values are JSON when they parse as JSON (numbers, ``true``, ``{"SO": 0.5}``, ``[1, 2]``), else a
    comma-separated list continues until the next ``key=``: ``"<strategy>:muscles_off=SO,IR,redistribute=true"``.
    """
    if not isinstance(spec, str) or not spec.strip():
        raise OptionError("strategy", f"must be a non-empty string such as '{DEFAULT_STRATEGY}:tolerance=1e-10'")
    name, _, rest = spec.strip().partition(":")
    options: dict[str, Any] = {}
    if rest:
        parts: list[str] = []
        depth = 0
        buf = ""
        for ch in rest:
            depth += ch in "[{"
            depth -= ch in "]}"
            if ch == "," and depth == 0:
                parts.append(buf)
                buf = ""
            else:
                buf += ch
        parts.append(buf)
        key = None
        for p in parts:
            if "=" in p and not p.startswith(("[", "{")):
                key, _, val = p.partition("=")
                key = key.strip()
                if not key:
                    raise OptionError("strategy", f"empty option name in {spec!r}")
                options[key] = val
            elif key is None:
                raise OptionError("strategy", f"expected key=value after ':' in {spec!r}")
            else:
                options[key] = f"{options[key]},{p}"
        options = {k: _parse_value(v) for k, v in options.items()}
    return name.strip(), options


def _fast(strat: Strategy, scalars: dict[str, Any], model: EyeModel, T: tuple[float, float, float],
          gaze: Any) -> AllocationResult | None:
    """The fast path's answer for one parsed torque, or None when the batched engine must answer."""
    g = parse_gaze(gaze)
    return None if g is False else allocate_one(strat, scalars, model, T, g)


def fast_path_accepts(torque: Any, gaze: Any = None, *, strategy: str = DEFAULT_STRATEGY,
                      options: dict[str, Any] | None = None, model: Any = None) -> bool:
    """Whether :func:`allocate` answers this request on the small-problem fast path (``True``) or hands
    it to the batched engine (``False``: unattainable torques, rotation-vector gazes, other backends…).
    Both give the same result; this only says which path ran (benchmarks report the share)."""
    m = resolve_model(model, None)
    strat, _, scalars = _resolved(strategy, dict(options or {}), m)
    T = parse_torque(torque)
    return T is not None and _fast(strat, scalars, m, T, gaze) is not None
