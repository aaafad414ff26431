"""What processing a recording costs, for a server's budget: the allocation's price (the strategy's own
declaration, :meth:`allocator.formulations.Strategy.cost`, for the samples as one batch — through the
temporal allocation's own, :func:`allocator.temporal.sequence_cost`, when ``temporal`` is on) plus the
recording's own work per sample.

* :data:`PER_SAMPLE_S`: filtering, Listing's-law kinematics (nine rotation evaluations), physiology and
  tissue, the output columns; measured ≈ 50 µs/sample under load, priced at twice that;
* :data:`PER_SAMPLE_RESOLVE_S` on top when :func:`.allocation.allocate_segment` may solve every sample on
  its own: static allocation with physiology bounds (active bounds or a tonic floor) and a strategy that
  declares neither :attr:`~allocator.formulations.Strategy.row_boxes` (one batch with per-row boxes) nor
  :attr:`~allocator.formulations.Strategy.box_optimal` (only the samples outside their box re-solved),
  or a tonic floor with a strategy that is only ``box_optimal`` (then most samples leave the user's box),
  or a tonic floor with the temporal allocation (every step re-solved as a step of its own, ≈ 4 ms each):
  measured 3.5 ms (one-row batches) to 13 ms (``allocate_at``) per sample;
* :data:`PER_SAMPLE_BYTES` per sample and muscle: the columns kept for the outputs (times, gaze, ω, α, the
  torque components, tensions, status, residual), a few copies of each.

Checked (issue 21 audit; ``service.adapter.recording_one`` in a fresh process, CPU by
``time.process_time``, peak by the growth of ``ru_maxrss``; 2-core machine at load average 8; a 1 kHz
sinusoidal recording): 10 000 samples with the defaults 16 µs CPU and 0.5 kB per sample and muscle
(declared, with the allocation's own price and the service's: 140 µs and 2.6 kB); 1 000 samples with
``pseudo_inverse`` and physiology (every sample its own solve) 1.4 ms and 0.57 kB (declared 20 ms and
2.5 kB). The declarations err high by 5–15×, within the calibration's "useful" range.
"""

from __future__ import annotations

from typing import Any

__all__ = ["recording_cost", "PER_SAMPLE_S", "PER_SAMPLE_RESOLVE_S", "PER_SAMPLE_BYTES"]

PER_SAMPLE_S = 1e-4
PER_SAMPLE_RESOLVE_S = 2e-2
PER_SAMPLE_BYTES = 1024


def _declares(strategy: str, attribute: str) -> bool:
    from ..formulations import STRATEGIES

    cls = STRATEGIES.get(strategy) if isinstance(strategy, str) else None
    return bool(getattr(cls, attribute, False))


def resolved_per_sample(strategy: str, physiology: Any, temporal: Any = None) -> bool:
    """Whether every sample may be a solve of its own: ``physiology`` as a request gives it (True/None
    for the defaults, False for none, or a mapping of :class:`allocator.dynamics.HillParameters`
    fields); ``temporal`` as a request gives it (None/False = static)."""
    if physiology is False:
        return False
    tonic = physiology.get("tonic_activation", 0) if isinstance(physiology, dict) else 0
    active = physiology.get("active", True) if isinstance(physiology, dict) else True
    if temporal is not None and temporal is not False:
        # a tonic floor puts most steps outside the sequence's one box: each re-solved as a step of its own
        return bool(tonic)
    if not (tonic or active is not False) or _declares(strategy, "row_boxes"):
        return False
    return bool(tonic) or not _declares(strategy, "box_optimal")


def recording_cost(cpu_s: float, peak_bytes: int, samples: int, muscles: int, strategy: str,
                   physiology: Any = True, temporal: Any = None) -> tuple[float, int]:
    """(CPU s, peak bytes) of processing ``samples`` samples on ``muscles`` muscles with ``strategy``
    whose declaration for the samples as one batch is ``cpu_s``, ``peak_bytes``; ``temporal`` the
    request's temporal options (None/False: static; True or a mapping with ``horizon``)."""
    samples, muscles = max(1, int(samples)), max(1, int(muscles))
    if temporal is not None and temporal is not False:
        from ..temporal import sequence_cost

        horizon = temporal.get("horizon", "causal") if isinstance(temporal, dict) else "causal"
        cpu_s, peak_bytes = sequence_cost(cpu_s, peak_bytes, samples, muscles, horizon)
    per = PER_SAMPLE_S + (PER_SAMPLE_RESOLVE_S if resolved_per_sample(strategy, physiology, temporal) else 0.0)
    return cpu_s + samples * per, peak_bytes + samples * muscles * PER_SAMPLE_BYTES
