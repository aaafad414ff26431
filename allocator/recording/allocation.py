"""The one place where a recording's torques are allocated to the muscles: :func:`allocate_segment`.

Each valid segment is allocated on its own (no state crosses a gap). Today every sample is allocated
independently by :func:`allocator.allocate_batch` (any strategy); the temporal allocation of issue 22
(``allocator.allocate_sequence``: smoothing, rate limits, activation dynamics, built on the engine's
per-row bounds) is meant to replace the body of this function — it takes the segment's times for
that reason — with no change anywhere else.

Physiology bounds, as :func:`allocator.dynamics.allocation.allocate_at` defines them (length-scaled upper
bound ``min(upper, F_max f_L/λ)`` and, with a tonic floor, the lower bound ``max(lower, a_t F_max
f_L/λ)``), vary from sample to sample while ``allocate_batch`` takes one box for the batch. So the
batch is solved with the user's (wider) box first; a sample whose answer already lies inside its own
box has the same answer under that box (shrinking a feasible set that still contains the optimum keeps
it optimal, for the lexicographic least residual too), and every other sample is re-solved with its
own box — the box ``allocate_at`` would build — as a one-row batch, and counted (``resolved_per_sample``). Strategies whose status or
answer depends on the box in other ways (``pseudo_inverse``'s ``above_maximum``, ``recruitment``'s
activation bounds) are solved sample by sample through ``allocate_at`` when physiology bounds are on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import allocate_batch
from .._model import EyeModel
from ..dynamics.allocation import allocate_at
from ..dynamics.physiology import HillParameters

__all__ = ["SegmentAllocation", "allocate_segment", "BOX_STRATEGIES"]

#: Strategies whose answer is the optimum of a problem over the box [lower, upper] (so the argument above holds).
BOX_STRATEGIES = ("nonnegative_qp", "min_activation")
#: Slack (N) when testing a batch answer against a sample's own box.
BOX_TOL_N = 1e-12


@dataclass(frozen=True, eq=False)
class SegmentAllocation:
    """One segment's answer: ``forces`` (N, n) LR-equivalent N, ``active_tensions`` (N, n) λF in N,
    ``status`` (N,) object, ``residual`` (N, 3) N·mm (requested active torque − produced),
    ``resolved_per_sample`` how many samples were re-solved with their own physiology box."""

    forces: np.ndarray
    active_tensions: np.ndarray
    status: np.ndarray
    residual: np.ndarray
    resolved_per_sample: int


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
) -> SegmentAllocation:
    """Allocate one segment. ``times_s`` (N,) s (unused until the temporal allocation); ``fick_deg`` (N, 2)
    [adduction, elevation]; ``rotations`` (N, 3, 3); ``net_torque``/``active_torque`` (N, 3) N·mm (module
    docstring); ``state`` the physiology's muscle state at the rotations (None when off)."""
    del times_s  # the temporal allocation (issue 22) will use it
    N = net_torque.shape[0]
    bounded = physiology is not None and (physiology.active or physiology.tonic_activation > 0)
    if bounded and strategy not in BOX_STRATEGIES:
        rows = np.arange(N)
        F = np.zeros((N, model.n_muscles))
        act = np.zeros_like(F)
        status = np.empty(N, dtype=object)
        resid = np.zeros((N, 3))
    else:
        r = allocate_batch(active_torque, gazes=fick_deg, model=model, strategy=strategy, **options)
        F = np.array(r.forces, dtype=float)
        act = np.array(r.tensions, dtype=float)
        status = np.array(r.status, dtype=object)
        resid = np.array(r.residual, dtype=float)
        rows = np.zeros(0, dtype=int)
        if bounded:
            upper = np.broadcast_to(np.asarray(r.upper, dtype=float), F.shape)
            lower = np.broadcast_to(np.asarray(r.lower, dtype=float), F.shape)
            if physiology.active:
                upper = np.minimum(upper, state.upper)
            if physiology.tonic_activation > 0:
                lower = np.maximum(lower, physiology.tonic_activation * state.upper)
            rows = np.flatnonzero(np.any((F > upper + BOX_TOL_N) | (F < lower - BOX_TOL_N), axis=1))
    if bounded and strategy in BOX_STRATEGIES:
        # The sample's own box, exactly allocate_at's (min/max with the user's bounds), as one-row batches.
        for i in rows:
            opts = {**options, "upper": upper[i].tolist(), "lower": lower[i].tolist()}
            a = allocate_batch(active_torque[i:i + 1], gazes=fick_deg[i:i + 1], model=model, strategy=strategy, **opts)
            F[i], act[i], status[i], resid[i] = a.forces[0], a.tensions[0], a.status[0], a.residual[0]
    else:
        for i in rows:
            a = allocate_at(model, rotations[i], net_torque[i], strategy=strategy, options=options,
                            physiology=physiology).allocation
            F[i], act[i], status[i], resid[i] = a.forces, a.tensions, a.status, a.residual
    return SegmentAllocation(F, act, status, resid, int(rows.size))
