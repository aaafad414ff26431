"""The only place where the service touches arrays: validated schemas → ``allocator`` calls → plain
JSON-ready values or JSON bytes. Routes call these functions (through
:class:`~service.dependencies.Solver`: on the loop when cheap, in a solver process otherwise) and do
no maths themselves.

Responses are serialised with orjson, arrays straight from numpy (no per-row lists of dicts). orjson
would write a NaN or an infinity as ``null``, against the response schemas, so every answer is
checked first: a non-finite number in it is a 422 ``non_finite_result`` that names the input that
caused it (the inline model, the options, or the torques) and the outputs affected.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from functools import lru_cache
from typing import Any

import math

import numpy as np
import orjson
from pydantic import BaseModel

import allocator
from allocator import AllocatorError, EyeModel, ModelError
from allocator.dynamics.hold import hold as hold_gaze
from allocator.groups import group_off_muscles
from allocator.model import resolve_model
from allocator.solvers import ALL_BACKENDS

from .errors import InputError
from .schemas.common import FRAME, FickGaze
from .schemas.eye_model import InlineEyeModel
from .schemas.options import accepted_forms

__all__ = [
    "model_for",
    "inline_model_fields",
    "allocate_one",
    "allocate_many_json",
    "allocate_block",
    "hold_one",
    "compare",
    "compare_json",
    "dumps",
    "checked",
    "NonFiniteResult",
    "describe_model",
    "describe_strategies",
    "readiness",
]


class NonFiniteResult(InputError):
    """A solve whose answer holds NaN or ±Infinity (422): the inputs are outside the numerically sound range."""

    error = "non_finite_result"


def dumps(obj: Any) -> bytes:
    """JSON bytes of a response (numpy arrays and scalars written directly)."""
    return orjson.dumps(obj, option=orjson.OPT_SERIALIZE_NUMPY)


def _non_finite_paths(obj: Any, path: str, out: list[str], limit: int = 5) -> None:
    if len(out) >= limit:
        return
    if isinstance(obj, float):
        if not math.isfinite(obj):
            out.append(path or "$")
    elif isinstance(obj, dict):
        for k, v in obj.items():
            _non_finite_paths(v, f"{path}.{k}" if path else str(k), out, limit)
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            _non_finite_paths(v, f"{path}[{i}]", out, limit)
    elif isinstance(obj, np.ndarray) and obj.dtype.kind == "f":
        bad = ~np.isfinite(obj)
        if bad.any():
            rows = np.unique(np.nonzero(bad)[0])[:limit].tolist()
            out.append(f"{path} (row{'s' if len(rows) > 1 else ''} {', '.join(map(str, rows))})")


def _finite(obj: Any) -> bool:
    """Whether every number in a response value is finite (the fast check; paths only on failure)."""
    t = type(obj)
    if t is float:
        return obj - obj == 0.0  # NaN and ±inf give NaN
    if t is dict:
        for v in obj.values():
            if not _finite(v):
                return False
        return True
    if t is list or t is tuple:
        for v in obj:
            if not _finite(v):
                return False
        return True
    if t is np.ndarray:
        return obj.dtype.kind != "f" or bool(np.isfinite(obj).all())
    if isinstance(obj, np.floating):
        return bool(np.isfinite(obj))
    return True


def _culprit(req: Any) -> str:
    """The input most likely to blame: an inline model, else options the client set, else the torques."""
    if isinstance(getattr(req, "model", None), InlineEyeModel):
        return "model"
    options = getattr(req, "options", None)
    if isinstance(options, BaseModel) and options.model_fields_set:
        return "options"
    return "torques" if hasattr(req, "torques") else "torque"


def checked(obj: Any, req: Any) -> Any:
    """``obj`` unchanged when every number in it is finite; else :class:`NonFiniteResult` naming the input."""
    if _finite(obj):
        return obj
    bad: list[str] = []
    _non_finite_paths(obj, "", bad)
    if bad:
        field = _culprit(req)
        raise NonFiniteResult(
            field,
            f"with these inputs the solve produced non-finite numbers (NaN or Infinity) in {', '.join(bad)}; "
            f"the {'inline model' if field == 'model' else field} is outside the range where the allocation is "
            "numerically meaningful (check λ, forces and coordinates, or the option values)",
            kind="non_finite_result",
        )
    return obj


@lru_cache(maxsize=16)
def _cached_model(name: str, eye: str | None) -> EyeModel:
    # EyeModel is immutable and a pure function of (name, eye): caching it keeps the app stateless.
    return resolve_model(name, eye)


def _inline_model(spec: InlineEyeModel, eye: str | None) -> EyeModel:
    """An inline geometry through the library's own checks; its errors name ``model.<field>``."""
    try:
        m = EyeModel.from_dict(spec.model_dump(by_alias=True, exclude_none=True))
    except ModelError as exc:
        raise _renamed(exc, "", "model.") from None
    return resolve_model(m, eye)


@contextmanager
def inline_model_fields(model: Any) -> Iterator[None]:
    """Inside: a library error about the model's data (``muscles.LR.…``, ``globe.…``) raised while an
    inline model is in use is renamed to the request's field, ``model.muscles.LR.…``."""
    try:
        yield
    except AllocatorError as exc:
        if isinstance(model, InlineEyeModel) and exc.field.startswith(("muscles", "globe")):
            raise _renamed(exc, "", "model.") from None
        raise


def model_for(model: str | InlineEyeModel | None, eye: str | None, default: str) -> EyeModel:
    """The bundled model ``model`` (or ``default``), or an inline geometry, for ``eye`` (``None``: the model's own)."""
    if isinstance(model, InlineEyeModel):
        return _inline_model(model, eye)
    return _cached_model(model or default, eye)


def _options(options: BaseModel) -> dict[str, Any]:
    # Only what the client set: the library applies its defaults, and the response echoes the request.
    return options.model_dump(exclude_unset=True)


def _gaze(gaze: BaseModel | None) -> dict[str, Any] | None:
    return None if gaze is None else gaze.model_dump()


def _allocation(r: allocator.AllocationResult) -> dict[str, Any]:
    d = r.to_dict()
    # The library's upper/upper_source (bound used and its origin) are not in the response schema yet.
    d.pop("upper", None), d.pop("upper_source", None)
    d.setdefault("minimal_sets", None)
    return d


def allocate_one(req: Any, default_model: str) -> dict[str, Any]:
    """POST /v1/allocate: one torque → :class:`~service.schemas.allocate.AllocationResponse` fields."""
    r = allocator.allocate(
        req.torque,
        strategy=req.strategy,
        model=model_for(req.model, req.eye, default_model),
        gaze=_gaze(req.gaze),
        **_options(req.options),
    )
    return _allocation(r)


def _batch_gazes(gaze: BaseModel | None, gazes: list[BaseModel | None] | None,
                 gazes_deg: list[list[float]] | None) -> Any:
    """One gaze for all rows, or per-row gazes. Per-row Fick gazes become an (N, 2) array of
    [horizontal_deg, vertical_deg] so the library takes its vectorised Listing path (None → [0, 0],
    which is primary position under Listing's law)."""
    if gazes_deg is not None:
        return np.asarray(gazes_deg, dtype=float)
    if gazes is None:
        return _gaze(gaze)
    if all(g is None or isinstance(g, FickGaze) for g in gazes):
        return np.array([[0.0, 0.0] if g is None else [g.horizontal_deg, g.vertical_deg] for g in gazes])
    return [_gaze(g) for g in gazes]


def _renamed(exc: AllocatorError, old: str, new: str) -> AllocatorError:
    """The same library error with its field renamed to the request's (``gazes`` → ``gaze``)."""
    if not exc.field.startswith(old):
        return exc
    return exc.renamed(new + exc.field[len(old):])


def _batch(torques: list[list[float]], strategy: str, options: BaseModel, model: EyeModel,
           gaze: BaseModel | None, gazes: list[BaseModel | None] | None = None,
           gazes_deg: list[list[float]] | None = None) -> allocator.BatchResult:
    try:
        return allocator.allocate_batch(
            np.asarray(torques, dtype=float), strategy=strategy, model=model,
            gazes=_batch_gazes(gaze, gazes, gazes_deg), **_options(options),
        )
    except AllocatorError as exc:
        # The library calls the batch gaze argument 'gazes'; the request's field may be another.
        if gazes_deg is not None:
            raise _renamed(exc, "gazes", "gazes_deg") from None
        raise (_renamed(exc, "gazes", "gaze") if gazes is None else exc) from None


def allocate_many_json(req: Any, default_model: str) -> bytes:
    """POST /v1/allocate/batch: one ``allocate_batch`` call → JSON bytes of
    :class:`~service.schemas.batch.BatchResponse` (serialised here, off the event loop)."""
    b = _batch(req.torques, req.strategy, req.options, model_for(req.model, req.eye, default_model),
               req.gaze, req.gazes, req.gazes_deg)
    return dumps(checked(batch_arrays(b, req.options), req))


def allocate_block(req: Any, default_model: str) -> dict[str, Any]:
    """/v1/stream: one sample or block (a validated batch request) → the answer's arrays (checked for
    non-finite numbers): ``muscles``, ``tensions`` (N), ``residual_torque`` (N·mm), ``residual_norm``, ``status``."""
    b = _batch(req.torques, req.strategy, req.options, model_for(req.model, req.eye, default_model),
               req.gaze, req.gazes, req.gazes_deg)
    return checked({
        "muscles": list(b.muscles),
        "tensions": b.tensions,
        "residual_torque": b.residual,
        "residual_norm": b.residual_norm,
        "status": [str(s) for s in b.status.tolist()],
    }, req)


def hold_one(req: Any, default_model: str) -> dict[str, Any]:
    """POST /v1/hold: validated request → :class:`~service.schemas.hold.HoldResponse` fields."""
    def switch(v: Any) -> Any:
        # Objects carry only what the client set, so the library applies its own defaults.
        return v.model_dump(exclude_unset=True) if isinstance(v, BaseModel) else v

    with inline_model_fields(req.model):
        r = hold_gaze(
            _gaze(req.gaze),
            strategy=req.strategy,
            model=model_for(req.model, req.eye, default_model),
            physiology=switch(req.physiology),
            tissue=switch(req.tissue),
            **_options(req.options),
        )
    d = r.to_dict()
    d.pop("rotation_matrix")
    d["allocation"] = _allocation(r.allocation)
    d["allocation"]["options"] = _options(req.options)
    return d


def batch_arrays(b: allocator.BatchResult, options: BaseModel) -> dict[str, Any]:
    """:class:`~service.schemas.batch.BatchResponse` fields with the numeric arrays left as numpy arrays
    (C-contiguous, for orjson); not BatchResult.to_dict(), which also converts the echoed torques."""
    c = np.ascontiguousarray
    return {
        "n": len(b),
        "muscles": list(b.muscles),
        "strategy": b.strategy,
        "options": _options(options),
        "model": b.model,
        "eye": b.eye,
        "wrap": b.wrap,
        "forces": c(b.forces, dtype=float),
        "tensions": c(b.tensions, dtype=float),
        "produced_torque": c(b.produced_torque, dtype=float),
        "residual_torque": c(b.residual, dtype=float),
        "residual_norm": c(b.residual_norm, dtype=float),
        "status": [str(x) for x in b.status.tolist()],
        "status_counts": b.status_counts(),
        "active_count": c(b.active.sum(axis=1), dtype=np.int64),
        "internal_load": c(b.internal_load, dtype=float),
        "co_contraction": c(b.co_contraction, dtype=float),
        "objective": c(b.objective, dtype=float),
        "backend": [str(x) for x in b.backend.tolist()],
        "n_reference": int(b.n_reference),
        "solve_time_s": float(b.solve_time_s),
    }


def compare(req: Any, default_model: str) -> dict[str, Any]:
    """POST /v1/compare: every strategy entry runs the torques as one batch."""
    model = model_for(req.model, req.eye, default_model)
    counts: dict[str, int] = {}
    for e in req.strategies:
        counts[e.strategy] = counts.get(e.strategy, 0) + 1
    seen: dict[str, int] = {}
    taken = {e.label for e in req.strategies if e.label is not None}
    results = []
    for e in req.strategies:
        seen[e.strategy] = seen.get(e.strategy, 0) + 1
        label = e.label
        if label is None:
            label = e.strategy if counts[e.strategy] == 1 else f"{e.strategy}#{seen[e.strategy]}"
            while label in taken:
                label += "'"
            taken.add(label)
        b = _batch(req.torques, e.strategy, e.options, model, req.gaze)
        results.append({
            "label": label,
            "strategy": e.strategy,
            "options": _options(e.options),
            "allocations": [_allocation(b.row(i)) for i in range(len(b))],
        })
    return {
        "muscles": list(model.muscles),
        "model": model.name,
        "eye": model.eye,
        "torques": [list(t) for t in req.torques],
        "results": results,
    }


def compare_json(req: Any, default_model: str) -> bytes:
    """POST /v1/compare as JSON bytes (checked for non-finite numbers)."""
    return dumps(checked(compare(req, default_model), req))


def describe_model(q: Any, default_model: str) -> dict[str, Any]:
    """GET /v1/model: the geometry and G, path lengths at the query's Fick gaze."""
    m = model_for(q.model, q.eye, default_model)
    gaze = None
    if q.horizontal_deg is not None or q.vertical_deg is not None:
        gaze = {"horizontal_deg": q.horizontal_deg or 0.0, "vertical_deg": q.vertical_deg or 0.0}
    G = m.moment_matrix(gaze)
    lengths = m.path_lengths(gaze)
    d = m.to_dict()
    by_muscle = {}
    for i, mu in enumerate(d["muscles"]):
        by_muscle[mu["name"]] = {
            "long_name": mu["long_name"],
            "origin_mm": mu["origin_mm"],
            "insertion_mm": mu["insertion_mm"],
            "pulley_mm": mu["pulley_mm"],
            "lambda": mu["lambda"],
            "max_force_N": mu["max_force_N"],
            "optimal_fiber_length_mm": mu.get("optimal_fiber_length_mm"),
            "tendon_slack_length_mm": mu.get("tendon_slack_length_mm"),
            "moment_column_mm": G[:, i].tolist(),
            "path_length_mm": float(lengths[i]),
        }
    return {
        "name": m.name,
        "title": m.title,
        "eye": m.eye,
        "wrap": m.wrap,
        "muscle_set": m.muscle_set,
        "content_hash": m.content_hash,
        "sources": {str(k): str(v) for k, v in m.sources.items()},
        "frame": f"{FRAME}, origin at the globe centre, mm",
        "muscles": list(m.muscles),
        "globe": {"mass_g": m.globe_mass_g, "radius_mm": m.globe_radius_mm, "inertia_kg_mm2": m.inertia_kg_mm2},
        "gaze": gaze,
        "moment_matrix": G.tolist(),
        "by_muscle": by_muscle,
        "available_models": list(allocator.bundled_models()),
    }


def describe_strategies() -> dict[str, Any]:
    """GET /v1/strategies."""
    return {
        # Each option's ``type`` as a request body takes it (the library also takes lists per muscle).
        "strategies": [{**s, "options": [{**o, "type": accepted_forms(o["kind"], o["type"])} for o in s["options"]]}
                       for s in allocator.strategies()],
        "backends": list(allocator.backends()),
        "groups": [{"name": g, "muscles_off": list(group_off_muscles(g))} for g in allocator.GROUPS],
    }


def readiness(default_model: str) -> dict[str, Any]:
    """GET /readyz: the default model loads, the default strategy solves a small torque, backends import."""

    problems: list[str] = []
    name = content_hash = None
    try:
        m = model_for(None, None, default_model)
        name, content_hash = m.name, m.content_hash
        r = allocator.allocate([1.0, 0.0, 0.0], model=m)
        if r.status != "optimal":
            problems.append(f"test solve of [1, 0, 0] N·mm returned status {r.status!r}")
    except Exception as exc:  # noqa: BLE001 - readiness reports any failure as a problem, in words
        problems.append(f"default model {default_model!r} or test solve failed: {type(exc).__name__}: {exc}")
    available = list(allocator.backends())
    return {
        "status": "ready" if not problems else "not_ready",
        "model": name,
        "content_hash": content_hash,
        "backends": available,
        "unavailable_backends": [b for b in ALL_BACKENDS if b not in available],
        "problems": problems,
    }


def _sequence(req: Any, model: EyeModel, state: Any = None) -> Any:
    """One ``allocate_sequence`` call from a validated sequence request (or a stream block with ``state``)."""
    from allocator.temporal import allocate_sequence

    tc = req.temporal
    try:
        return allocate_sequence(
            np.asarray(req.torques, dtype=float), strategy=req.strategy, model=None if state is not None else model,
            gazes=_batch_gazes(req.gaze, req.gazes, req.gazes_deg), times_s=req.times_s, dt_s=req.dt_s,
            **({} if state is not None else dict(smoothing=tc.smoothing, rate_limit_N_per_s=tc.rate_limit_N_per_s,
                                                  activation_ms=tc.activation_ms, initial=req.initial,
                                                  horizon=req.horizon)),
            state=state, **({} if state is not None else _options(req.options)),
        )
    except AllocatorError as exc:
        if req.gazes_deg is not None:
            raise _renamed(exc, "gazes", "gazes_deg") from None
        raise (_renamed(exc, "gazes", "gaze") if req.gazes is None else exc) from None


def sequence_arrays(s: Any, options: BaseModel) -> dict[str, Any]:
    """:class:`~service.schemas.sequence.SequenceResponse` fields of a sequence result."""
    names = s.muscles
    return {
        **batch_arrays(s.batch, options),
        "limits": [{m: lab for m, lab in zip(names, row) if lab} for row in s.limits.tolist()],
        "switched": s.switched.tolist(),
        "switches": s.switches,
        "horizon": s.horizon,
        "temporal": s.settings,
    }


def allocate_sequence_json(req: Any, default_model: str) -> bytes:
    """POST /v1/allocate/sequence → JSON bytes of :class:`~service.schemas.sequence.SequenceResponse`."""
    s = _sequence(req, model_for(req.model, req.eye, default_model))
    return dumps(checked(sequence_arrays(s, req.options), req))


def start_stream_sequence(config: Any, temporal: Any, model: EyeModel) -> Any:
    """A stream connection's sequence state from its validated config and ``temporal`` settings."""
    from allocator.temporal import start_sequence

    return start_sequence(strategy=config.strategy, model=model, smoothing=temporal.smoothing,
                          rate_limit_N_per_s=temporal.rate_limit_N_per_s, activation_ms=temporal.activation_ms,
                          **_options(config.options))


def stream_sequence_block(req: Any, state: Any) -> tuple[dict[str, Any], Any]:
    """One stream block through the connection's causal sequence: (the answer's arrays, the state
    advanced past the block). It may run in a solver process, where ``state`` is a copy: the caller
    keeps the returned state, and only on success, so a failed block leaves the session as it was.
    On the event loop too: the block advances a copy, so a failure after the solve (a non-finite
    answer) leaves ``state`` untouched."""
    state = state.copy()
    s = _sequence(req, None, state)
    names = s.muscles
    return checked({
        "muscles": list(names),
        "tensions": s.batch.tensions,
        "residual_torque": s.batch.residual,
        "residual_norm": s.batch.residual_norm,
        "status": [str(x) for x in s.status.tolist()],
        "limits": [{m: lab for m, lab in zip(names, row) if lab} for row in s.limits.tolist()],
        "switched": s.switched.tolist(),
    }, req), state


def _json_column(v: np.ndarray) -> list[Any]:
    """A column as JSON values: NaN → null (outside segments a value is undefined, not an error)."""
    if v.dtype == object:
        return [str(x) for x in v.tolist()]
    if v.dtype.kind in "iub":
        return v.tolist()
    return [x if math.isfinite(x) else None for x in v.tolist()]


def recording_one(req: Any, default_model: str) -> dict[str, Any]:
    """A validated /v1/recording request → :class:`~service.schemas.recording.RecordingResponse` fields."""
    from allocator.recording import Recording, RecordingError, process_recording

    nan = float("nan")
    n = len(req.times_s)
    for name in ("rightward_deg", "upward_deg"):
        if len(getattr(req, name)) != n:
            raise RecordingError(name, f"has {len(getattr(req, name))} values, times_s {n}")
    for k, b in enumerate(req.blinks_s or ()):
        if len(b) != 2:  # checked before the reshape below, which would fail on it (a 500)
            raise RecordingError(f"blinks_s[{k}]", f"has {len(b)} values; each blink is [start, end] in seconds")
    blinks = np.array(req.blinks_s, dtype=float).reshape(-1, 2) if req.blinks_s else np.zeros((0, 2))
    t = np.asarray(req.times_s, dtype=float)
    rate = req.sample_rate_hz or (1.0 / float(np.median(np.diff(t))) if n > 1 and np.all(np.diff(t) > 0) else 1.0)
    rec = Recording(times_s=t - t[0], rightward_deg=np.array([nan if x is None else x for x in req.rightward_deg]),
                    upward_deg=np.array([nan if x is None else x for x in req.upward_deg]), eye=req.eye,
                    sample_rate_hz=rate, blinks=blinks - t[0], blocks=np.array([[0.0, t[-1] - t[0]]]),
                    source={"name": "request", "format": "json"})
    with inline_model_fields(req.model):
        r = process_recording(
            rec, strategy=req.strategy, model=model_for(req.model, req.eye, default_model),
            physiology=_switch(req.physiology), tissue=_switch(req.tissue), filter=req.filter.model_dump(),
            margin_ms=req.margin_ms, validate=False,
            temporal=None if req.temporal is None else req.temporal.model_dump(), **_options(req.options))
    cols = r.columns()
    cols["t_s"] = cols["t_s"] + t[0]
    return {"muscles": list(r.muscles), "samples": {k: _json_column(np.asarray(v)) for k, v in cols.items()},
            "segments": [[int(a), int(b)] for a, b in r.segments],
            "saccades": [{k: (v.item() if hasattr(v, "item") else v) for k, v in s.items()} for s in r.saccades],
            "manifest": _finite_tree({k: v for k, v in r.manifest.items() if k != "timing_s"})}


def _finite_tree(o: Any) -> Any:
    if isinstance(o, dict):
        return {str(k): _finite_tree(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite_tree(v) for v in o]
    if isinstance(o, np.ndarray):
        return _finite_tree(o.tolist())
    if isinstance(o, (float, np.floating)):
        return float(o) if math.isfinite(o) else None
    if isinstance(o, np.integer):
        return int(o)
    return o


def _switch(v: Any) -> Any:
    # Objects carry only what the client set, so the library applies its own defaults.
    return v.model_dump(exclude_unset=True) if isinstance(v, BaseModel) else v
