"""The one builder of every result: :class:`~allocator._result.BatchResult` (the batched engine and
small batches answered by the fast path) and :class:`~allocator._result.AllocationResult` (one
request on the fast path; :meth:`BatchResult.row` slices a built batch).

A strategy returns only forces, statuses, backends and certificates (a :class:`._base.RawSolution`
for many rows, a :class:`._base.FastAnswer` for one); the diagnostics are computed here by the one
compiled per-row code (:mod:`._diagnostics`), and the fields every result of a (strategy, options,
model) shares — strategy, options, model, eye, wrap, tolerance, upper bounds and their source — come
from :func:`result_context`, so no path can leave one out. Both builders check that they set every
field of the dataclass (a new field must be added here or construction fails).
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from .._bounds import upper_source
from .._result import BOUND_CODES, AllocationResult, BatchResult

__all__ = ["result_context", "batch_result", "batch_of_answers", "row_result"]

_ONE_ROW = None


def _bind_one_row():
    """:func:`._diagnostics.one_row` (compiled: numba), imported on first use and bound once (the
    one-request path would pay an import statement per call)."""
    global _ONE_ROW
    from ._diagnostics import one_row

    _ONE_ROW = one_row
    return one_row


_BATCH_FIELDS = frozenset(BatchResult.__dataclass_fields__)
_BOUND_LABELS = tuple(BOUND_CODES)


def result_context(strategy: Any, model: Any, resolved: dict[str, Any]) -> dict[str, Any]:
    """The fields shared by every result of ``strategy`` (its options) on ``model``: ``strategy``,
    ``model``, ``eye``, ``wrap``, ``tolerance`` (N), ``lower`` and ``upper`` (n,) N read-only, and
    ``upper_source`` (in words). ``options`` is copied per result from ``strategy.options``."""
    lower = np.array(resolved["lower"], dtype=float)
    upper = np.array(resolved["upper"], dtype=float)
    lower.setflags(write=False)
    upper.setflags(write=False)
    return {"strategy": strategy.name, "model": model.name, "eye": model.eye, "wrap": model.wrap,
            "tolerance": strategy.tolerance(), "lower": lower, "upper": upper,
            "upper_source": upper_source(strategy.options, model)}


def batch_result(strategy: Any, model: Any, resolved: dict[str, Any], G: np.ndarray, torques: np.ndarray, gazes: Any,
                 raw: Any, elapsed: float, context: dict[str, Any] | None = None) -> BatchResult:
    """The :class:`BatchResult` of ``raw`` (a :class:`._base.RawSolution`: forces (N, n) N, statuses,
    backends, certificates) for torques (N, 3) N·mm with G (1 | N, 3, n) mm, with every diagnostic
    (one compiled pass over the rows). ``elapsed`` (s) is the solve time; ``context`` is
    :func:`result_context`'s (computed when not given)."""
    ctx = context if context is not None else result_context(strategy, model, resolved)
    F = np.ascontiguousarray(raw.forces, dtype=float)
    tol = ctx["tolerance"]
    from ._diagnostics import row_diagnostics  # compiled (numba): imported on first use

    d = row_diagnostics(G, F, torques, model.lam, resolved["weights"], resolved["lower"], resolved["upper"], tol)
    fields = dict(
        muscles=model.muscles,
        forces=F,
        tensions=d.tensions,
        torque=torques,
        produced_torque=d.produced,
        residual=d.residual,
        residual_norm=d.residual_norm,
        status=np.asarray(raw.status, dtype=object),
        active=d.active,
        bound_code=d.bound,
        negative=d.negative,
        null_space_forces=d.null,
        internal_load=d.internal,
        co_contraction=d.co,
        co_contraction_index=d.co_idx,
        objective=d.objective,
        certificate=np.asarray(raw.certificate, dtype=float),
        backend=np.asarray(raw.backend, dtype=object),
        options=dict(strategy.options),
        gazes=gazes,
        solve_time_s=elapsed,
        n_reference=raw.n_reference,
        switched_off=raw.switched_off,
        minimal_sets=raw.minimal_sets,
        extra=raw.extra or {},
        **ctx,
    )
    if fields.keys() != _BATCH_FIELDS:
        raise TypeError(f"fields differ from BatchResult's: {sorted(_BATCH_FIELDS ^ fields.keys())}")
    return BatchResult(**fields)


def batch_of_answers(strategy: Any, model: Any, resolved: dict[str, Any], scalars: dict[str, Any], requests: list[Any],
                     answers: list[Any], gazes: Any, shared_gaze: bool, elapsed: float) -> BatchResult:
    """The :class:`BatchResult` of fast-path ``answers`` (one :class:`._base.FastAnswer` per row) to
    ``requests`` (:class:`._one_row.FastRequest`), by :func:`batch_result` as a batch from the
    engine: the rows' G stacked (N, 3, n), or the first row's (1, 3, n) when every row has the same
    gaze (``shared_gaze``: the engine's shared-G diagnostics), the answers as a RawSolution."""
    rows = requests[:1] if shared_gaze else requests
    G = np.array([(r.gx, r.gy, r.gz) for r in rows], dtype=np.float64)
    T = np.array([r.torque for r in requests], dtype=np.float64)
    sets = [a.minimal_sets for a in answers]
    keys = tuple(answers[0].extra or ())
    if any(tuple(a.extra or ()) != keys for a in answers):
        raise ValueError(f"{strategy.name}: fast-path answers of one batch have different extras")
    raw = SimpleNamespace(  # a RawSolution's fields
        forces=np.array([a.forces for a in answers], dtype=np.float64),
        status=np.array([a.status for a in answers], dtype=object),
        backend=np.array([a.backend for a in answers], dtype=object),
        certificate=np.array([a.certificate for a in answers], dtype=float),
        n_reference=0,
        switched_off=None,
        minimal_sets=None if all(s is None for s in sets) else [list(s or ()) for s in sets],
        extra={k: np.array([a.extra[k] for a in answers]) for k in keys},
    )
    ctx = scalars.get("_context")
    if ctx is None:
        ctx = scalars["_context"] = result_context(strategy, model, scalars)
    return batch_result(strategy, model, resolved, G, T, gazes, raw, elapsed, context=ctx)


def row_result(strategy: Any, model: Any, scalars: dict[str, Any], request: Any, answer: Any, gaze: Any,
               elapsed: float) -> AllocationResult:
    """The :class:`AllocationResult` of one fast-path ``answer`` (a :class:`._base.FastAnswer`) to
    ``request`` (a :class:`._one_row.FastRequest`), by the same compiled per-row diagnostics as a
    batch (:func:`._diagnostics.one_row`). ``scalars``: the strategy's
    :meth:`~._base.Strategy.fast_scalars` (its result context is cached there)."""
    ctx = scalars.get("_context")
    if ctx is None:
        ctx = scalars["_context"] = result_context(strategy, model, scalars)  # idempotent across threads
    names = model.muscles
    Gc = np.array((request.gx, request.gy, request.gz))[:, :, None]  # (3, n, 1) component-major
    Fa = np.array([answer.forces], dtype=np.float64)
    Ta = np.array([request.torque], dtype=np.float64)
    for arr in (Gc, Fa, Ta):
        arr.flags.writeable = False  # the kernel's one compiled signature takes read-only inputs
    d = (_ONE_ROW or _bind_one_row())(Gc, Fa, Ta, _lam(model, scalars), scalars["_w_array"], scalars["_l_array"], scalars["_u_array"], ctx["tolerance"])
    bound = {name: _BOUND_LABELS[c] for name, c in zip(names, d.bound.tolist())}
    active = tuple(name for name, on in zip(names, d.active.tolist()) if on)
    negative = tuple(name for name, on in zip(names, d.negative.tolist()) if on)
    rnorm, internal, co, co_idx, objective = d.scalars.tolist()
    for arr in (d.tensions, d.null, d.produced, d.residual):
        arr.flags.writeable = False
    return AllocationResult._trusted(
        muscles=names,
        forces=Fa[0],
        tensions=d.tensions,
        torque=Ta[0],
        produced_torque=d.produced,
        residual=d.residual,
        residual_norm=rnorm,
        status=answer.status,
        active=active,
        negative=negative,
        bound=bound,
        null_space_forces=d.null,
        internal_load=internal,
        co_contraction=co,
        co_contraction_index=co_idx,
        objective=objective,
        certificate=answer.certificate,
        backend=answer.backend,
        strategy=ctx["strategy"],
        options=dict(strategy.options),
        model=ctx["model"],
        eye=ctx["eye"],
        wrap=ctx["wrap"],
        gaze=gaze,
        tolerance=ctx["tolerance"],
        solve_time_s=elapsed,
        switched_off=(),
        minimal_sets=answer.minimal_sets,
        upper=ctx["upper"],
        upper_source=ctx["upper_source"],
    )


def _lam(model: Any, scalars: dict[str, Any]) -> np.ndarray:
    """λ (n,) of ``model`` as a read-only float64 array, made once per cached resolution."""
    lam = scalars.get("_lam_array")
    if lam is None:  # the scalars are cached per model object: one λ
        lam = np.array(model.lam, dtype=np.float64)
        lam.setflags(write=False)
        scalars["_lam_array"] = lam
    return lam
