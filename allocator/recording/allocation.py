"""The one place where a recording's torques are allocated to the muscles: :func:`allocate_segment`.

Each valid segment is allocated on its own: no state crosses a gap (a temporal sequence starts afresh
at each segment, from the static answer of its first sample).

**Static** (``temporal`` None, the default): every sample on its own, by :func:`allocator.allocate_batch`
(any strategy).

**Temporal** (``temporal`` a :class:`TemporalRequest`): the segment as one sequence of
:func:`allocator.allocate_sequence` (issue 22: smoothing ρ, force-rate limits, activation dynamics,
causal or whole horizon; the strategies it takes, :func:`allocator.temporal.sequence_strategies`),
with the segment's own sample times.

**Physiology bounds**, as :func:`allocator.dynamics.allocation.allocate_at` defines them (length-scaled
upper bound ``min(upper, F_max f_L/λ)`` when ``physiology.active``; with a tonic floor a_t, the lower
bound ``max(lower, a_t F_max f_L/λ)``), vary from sample to sample. Who handles that is declared by the
strategy (:class:`allocator.formulations.Strategy`), never by its name here:

* static, ``row_boxes``: one batch with one box per row (:meth:`Strategy.run_in_boxes`; the engine's
  per-row bounds) — no sample is re-solved;
* static, ``box_optimal`` only: the batch with the user's (wider) box first; a sample whose answer lies
  in its own box keeps it (a smaller feasible set that contains the optimum keeps it optimal), every
  other sample is re-solved with its own box as a one-row batch and counted (``resolved_per_sample``);
* static, neither (e.g. ``pseudo_inverse``'s ``above_maximum`` status, ``recruitment``'s bounds on
  activations): every sample through ``allocate_at``;
* temporal: ``allocate_sequence`` takes one box for the sequence (:mod:`allocator.temporal._box`), so
  the segment is solved with the user's box and every sample's answer is then checked against its own
  box. While all lie inside, the answer is exactly the one with per-sample boxes (by induction along
  the steps for the causal horizon — same answer at step t, so the same previous forces at t + 1 — and
  directly for the whole horizon's single QP), for a ``box_optimal`` strategy. At the first causal step
  k that leaves its box, the steps before k are kept, step k is solved on its own with its own box
  (``allocate_sequence`` on sample k, ``initial`` = F_{k−1}, ``dt_s`` = t_k − t_{k−1}: the very step
  of a per-sample-box sequence) and the sequence resumes at k + 1 from F_k (counted,
  ``resolved_per_sample``). When that cannot be done — the whole horizon, ``min_activation``'s
  hysteresis (no ``initial``), previous forces outside step k's box (``allocate_sequence`` refuses such
  an ``initial``), unequal sample intervals where the sequence resumes — the run stops with an
  :class:`~allocator.OptionError` naming the sample: nothing is clipped.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import allocate_batch
from .._api import _resolved
from .._errors import OptionError
from .._model import EyeModel
from .._problem import build_problem
from ..dynamics.allocation import allocate_at
from ..dynamics.physiology import HillParameters

__all__ = ["SegmentAllocation", "TemporalRequest", "allocate_segment", "parse_temporal", "TEMPORAL_KEYS"]

#: Slack (N) when testing an answer against a sample's own box.
BOX_TOL_N = 1e-12
#: The keys of a recording's ``temporal`` option (each as in :func:`allocator.allocate_sequence`).
TEMPORAL_KEYS = ("smoothing", "rate_limit_N_per_s", "activation_ms", "horizon")


@dataclass(frozen=True)
class TemporalRequest:
    """A recording's temporal options: ``smoothing`` ρ (dimensionless), ``rate_limit_N_per_s`` (N/s, a
    number or {muscle: N/s}, None = none), ``activation_ms`` (ms or the preset "upat", None = none),
    ``horizon`` causal | whole — passed to :func:`allocator.allocate_sequence` unchanged (it checks them)."""

    smoothing: Any = 0.0
    rate_limit_N_per_s: Any = None
    activation_ms: Any = None
    horizon: str = "causal"

    def to_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in TEMPORAL_KEYS}


def parse_temporal(value: Any) -> TemporalRequest | None:
    """None / False → None (static allocation); True → the temporal allocation with its defaults; a
    mapping with keys of :data:`TEMPORAL_KEYS`; a :class:`TemporalRequest`."""
    if value is None or value is False:
        return None
    if value is True:
        return TemporalRequest()
    if isinstance(value, TemporalRequest):
        return value
    if not isinstance(value, Mapping):
        raise OptionError("temporal", f"must be true, false or an object with keys {', '.join(TEMPORAL_KEYS)}, "
                                      f"got {type(value).__name__}", choices=TEMPORAL_KEYS)
    extra = [k for k in value if k not in TEMPORAL_KEYS]
    if extra:
        raise OptionError(f"temporal.{extra[0]}", "is not a temporal option", choices=TEMPORAL_KEYS)
    d = {k: value[k] for k in TEMPORAL_KEYS if k in value and value[k] is not None}
    return TemporalRequest(**d)


@dataclass(frozen=True, eq=False)
class SegmentAllocation:
    """One segment's answer: ``forces`` (N, n) LR-equivalent N, ``active_tensions`` (N, n) λF in N,
    ``status`` (N,) object, ``residual`` (N, 3) N·mm (requested active torque − produced),
    ``resolved_per_sample`` how many samples were re-solved with their own physiology box;
    ``physiology_boxes`` how the per-sample boxes were met (module docstring: ``none``, ``per_row``,
    ``re_solved``, ``allocate_at``, ``verified``, ``stepped``); with ``temporal``: ``limits`` (N, n) object (the limit
    bounding each muscle: rate, activation, upper, lower or ""), ``switches`` (active-set changes) and
    ``settings`` (the temporal options as resolved)."""

    forces: np.ndarray
    active_tensions: np.ndarray
    status: np.ndarray
    residual: np.ndarray
    resolved_per_sample: int
    physiology_boxes: str = "none"
    limits: np.ndarray | None = None
    switches: int = 0
    settings: dict[str, Any] = field(default_factory=dict)


def _boxes(model: EyeModel, lower: np.ndarray, upper: np.ndarray, physiology: HillParameters, state,
           N: int) -> tuple[np.ndarray, np.ndarray]:
    """Each sample's own box (N, n) N, exactly ``allocate_at``'s: the user's ``lower``/``upper`` (n,)
    with the length-scaled active bound and the tonic floor."""
    n = model.n_muscles
    hi = np.array(np.broadcast_to(upper, (N, n)), dtype=float)
    lo = np.array(np.broadcast_to(lower, (N, n)), dtype=float)
    if physiology.active:
        hi = np.minimum(hi, state.upper)
    if physiology.tonic_activation > 0:
        lo = np.maximum(lo, physiology.tonic_activation * state.upper)
    return lo, hi


def _outside(F: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(k,) rows whose forces leave their own box by more than :data:`BOX_TOL_N`."""
    return np.flatnonzero(np.any((F > hi + BOX_TOL_N) | (F < lo - BOX_TOL_N), axis=1))


def allocate_segment(
    model: EyeModel,
    times_s: np.ndarray,
    fick_deg: np.ndarray,
    rotations: np.ndarray,
    net_torque: np.ndarray,
    active_torque: np.ndarray,
    *,
    strategy: str,
    options: dict,
    physiology: HillParameters | None,
    state,
    temporal: TemporalRequest | None = None,
) -> SegmentAllocation:
    """Allocate one segment. ``times_s`` (N,) s (the temporal allocation's steps); ``fick_deg`` (N, 2)
    [adduction, elevation]; ``rotations`` (N, 3, 3); ``net_torque``/``active_torque`` (N, 3) N·mm (module
    docstring); ``state`` the physiology's muscle state at the rotations (None when off); ``temporal``
    None (static) or the temporal options."""
    bounded = physiology is not None and (physiology.active or physiology.tonic_activation > 0)
    if temporal is not None:
        return _temporal(model, times_s, fick_deg, active_torque, strategy, options, physiology, state, temporal,
                         bounded)
    N = net_torque.shape[0]
    if not bounded:
        r = allocate_batch(active_torque, gazes=fick_deg, model=model, strategy=strategy, **options)
        return SegmentAllocation(np.array(r.forces, dtype=float), np.array(r.tensions, dtype=float),
                                 np.array(r.status, dtype=object), np.array(r.residual, dtype=float), 0)
    strat, resolved, _ = _resolved(strategy, options, model)
    cls = type(strat)
    if cls.row_boxes:
        lo, hi = _boxes(model, resolved["lower"], resolved["upper"], physiology, state, N)
        r = strat.run_in_boxes(build_problem(model, active_torque, fick_deg), resolved, lo, hi)
        return SegmentAllocation(np.array(r.forces, dtype=float), np.array(r.tensions, dtype=float),
                                 np.array(r.status, dtype=object), np.array(r.residual, dtype=float), 0, "per_row")
    if cls.box_optimal:
        r = allocate_batch(active_torque, gazes=fick_deg, model=model, strategy=strategy, **options)
        F = np.array(r.forces, dtype=float)
        act = np.array(r.tensions, dtype=float)
        status = np.array(r.status, dtype=object)
        resid = np.array(r.residual, dtype=float)
        lo, hi = _boxes(model, np.asarray(r.lower, dtype=float), np.asarray(r.upper, dtype=float), physiology,
                        state, N)
        rows = _outside(F, lo, hi)
        # The sample's own box, exactly allocate_at's (min/max with the user's bounds), as one-row batches.
        for i in rows:
            opts = {**options, "upper": hi[i].tolist(), "lower": lo[i].tolist()}
            a = allocate_batch(active_torque[i:i + 1], gazes=fick_deg[i:i + 1], model=model, strategy=strategy, **opts)
            F[i], act[i], status[i], resid[i] = a.forces[0], a.tensions[0], a.status[0], a.residual[0]
        return SegmentAllocation(F, act, status, resid, int(rows.size), "re_solved")
    n = model.n_muscles
    F, act = np.zeros((N, n)), np.zeros((N, n))
    status, resid = np.empty(N, dtype=object), np.zeros((N, 3))
    for i in range(N):
        a = allocate_at(model, rotations[i], net_torque[i], strategy=strategy, options=options,
                        physiology=physiology).allocation
        F[i], act[i], status[i], resid[i] = a.forces, a.tensions, a.status, a.residual
    return SegmentAllocation(F, act, status, resid, N, "allocate_at")


def _box_error(model, times_s, k: int, F: np.ndarray, lo: np.ndarray, hi: np.ndarray, why: str) -> OptionError:
    i = int(np.flatnonzero((F > hi + BOX_TOL_N) | (F < lo - BOX_TOL_N))[0])
    return OptionError(
        "temporal",
        f"at t = {float(times_s[k]):.4f} s muscle {model.muscles[i]}'s force {F[i]:.6g} N leaves its physiology box "
        f"[{lo[i]:.6g}, {hi[i]:.6g}] N and {why}; the temporal allocation takes one box per sequence — turn "
        "physiology's bounds off (physiology={'active': false, 'tonic_activation': 0}) or the temporal allocation off",
        choices=("physiology.active", "physiology.tonic_activation", "temporal"))


def _temporal(model, times_s, fick_deg, active_torque, strategy, options, physiology, state,
              temporal: TemporalRequest, bounded: bool) -> SegmentAllocation:
    """The segment as causal/whole sequences (module docstring). With per-sample physiology boxes and
    the causal horizon, a step whose answer leaves its own box is solved again as one step of its own
    (``allocate_sequence`` on that sample with its own box as the bounds, ``initial`` = the previous
    step's forces and ``dt_s`` = the step) — exactly the per-sample-box step — and the sequence resumes
    after it from those forces; counted in ``resolved_per_sample``."""
    from ..temporal import allocate_sequence

    N, n = active_torque.shape[0], model.n_muscles
    t = np.asarray(times_s, dtype=float)
    base = dict(strategy=strategy, model=model, smoothing=temporal.smoothing,
                rate_limit_N_per_s=temporal.rate_limit_N_per_s, activation_ms=temporal.activation_ms,
                horizon=temporal.horizon)

    def run(a: int, b: int, initial, opts: dict):
        if a == 0:
            steps = {"times_s": t[a:b]}
        else:
            first = float(t[a] - t[a - 1])
            if b - a == 1:
                steps = {"dt_s": first}
            else:
                d = np.diff(t[a:b])
                if abs(d[0] - first) > 1e-9 * first:
                    raise OptionError("temporal", f"at t = {t[a]:.4f} s the sequence resumes after a re-solved step "
                                                  "and needs equal sample intervals there")
                steps = {"times_s": t[a:b]}
        return allocate_sequence(active_torque[a:b], gazes=fick_deg[a:b], initial=initial, **steps, **base, **opts)

    s = run(0, N, None, options)  # allocate_sequence checks the strategy and the temporal options first
    if not bounded:
        return SegmentAllocation(np.array(s.batch.forces, dtype=float), np.array(s.batch.tensions, dtype=float),
                                 np.array(s.batch.status, dtype=object), np.array(s.batch.residual, dtype=float), 0,
                                 "none", np.array(s.limits, dtype=object), s.switches, dict(s.settings, horizon=s.horizon))
    strat, resolved, _ = _resolved(strategy, options, model)
    if not type(strat).box_optimal:  # pragma: no cover - allocate_sequence takes box-optimal strategies only
        raise OptionError("temporal", f"strategy {strategy!r} does not declare its answer the optimum over its box")
    lo, hi = _boxes(model, resolved["lower"], resolved["upper"], physiology, state, N)
    F, act = np.zeros((N, n)), np.zeros((N, n))
    status, resid = np.empty(N, dtype=object), np.zeros((N, 3))
    limits = np.full((N, n), "", dtype=object)
    switched = np.zeros(N, dtype=bool)
    settings: dict[str, Any] = {}
    redone = 0

    def keep(s, a: int, m: int) -> None:
        b = s.batch
        F[a:a + m], act[a:a + m] = np.asarray(b.forces)[:m], np.asarray(b.tensions)[:m]
        status[a:a + m], resid[a:a + m] = np.asarray(b.status, dtype=object)[:m], np.asarray(b.residual)[:m]
        limits[a:a + m], switched[a:a + m] = np.asarray(s.limits, dtype=object)[:m], np.asarray(s.switched)[:m]

    pos = 0
    while True:
        settings = dict(s.settings, horizon=s.horizon)
        rows = _outside(np.asarray(s.batch.forces, dtype=float), lo[pos:], hi[pos:])
        if not rows.size:
            keep(s, pos, N - pos)
            break
        k = pos + int(rows[0])
        keep(s, pos, k - pos)
        if temporal.horizon != "causal":
            raise _box_error(model, t, k, np.asarray(s.batch.forces)[k - pos], lo[k], hi[k],
                             "the whole horizon solves the segment as one problem (no step can be re-solved alone)")
        own = {**options, "lower": lo[k].tolist(), "upper": hi[k].tolist()}
        try:
            one = run(k, k + 1, None if k == 0 else F[k - 1], own)
        except OptionError as exc:
            if not exc.field.startswith("initial"):
                raise
            raise _box_error(model, t, k, np.asarray(s.batch.forces)[k - pos], lo[k], hi[k],
                             f"the step cannot be re-solved on its own ({exc.field}: {exc.reason})") from None
        keep(one, k, 1)
        redone += 1
        pos = k + 1
        if pos >= N:
            break
        s = run(pos, N, F[k].copy(), options)
    return SegmentAllocation(F, act, status, resid, redone, "stepped" if redone else "verified", limits,
                             int(switched.sum()), settings)
