"""What processing a recording costs, for a server's budget: the allocation's price (the strategy's own
declaration, :meth:`allocator.formulations.Strategy.cost`, for the samples as one batch) plus the
recording's own work per sample.

* :data:`PER_SAMPLE_S`: filtering, Listing's-law kinematics (nine rotation evaluations), physiology and
  tissue, the output columns; measured ≈ 50 µs/sample under load, priced at twice that;
* :data:`PER_SAMPLE_RESOLVE_S` on top when :func:`.allocation.allocate_segment` solves every sample on its
  own (physiology bounds with a strategy outside :data:`.allocation.BOX_STRATEGIES`, or a tonic floor):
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

from .allocation import BOX_STRATEGIES

__all__ = ["recording_cost", "PER_SAMPLE_S", "PER_SAMPLE_RESOLVE_S", "PER_SAMPLE_BYTES"]

PER_SAMPLE_S = 1e-4
PER_SAMPLE_RESOLVE_S = 2e-2
PER_SAMPLE_BYTES = 1024


def resolved_per_sample(strategy: str, physiology: Any) -> bool:
    """Whether every sample is a solve of its own: ``physiology`` as a request gives it (True/None for
    the defaults, False for none, or a mapping of :class:`allocator.dynamics.HillParameters` fields)."""
    if physiology is False:
        return False
    tonic = physiology.get("tonic_activation", 0) if isinstance(physiology, dict) else 0
    active = physiology.get("active", True) if isinstance(physiology, dict) else True
    return bool(tonic) or (active is not False and strategy not in BOX_STRATEGIES)


def recording_cost(cpu_s: float, peak_bytes: int, samples: int, muscles: int, strategy: str,
                   physiology: Any = True) -> tuple[float, int]:
    """(CPU s, peak bytes) of processing ``samples`` samples on ``muscles`` muscles with ``strategy``
    whose declaration for the samples as one batch is ``cpu_s``, ``peak_bytes``."""
    samples, muscles = max(1, int(samples)), max(1, int(muscles))
    per = PER_SAMPLE_S + (PER_SAMPLE_RESOLVE_S if resolved_per_sample(strategy, physiology) else 0.0)
    return cpu_s + samples * per, peak_bytes + samples * muscles * PER_SAMPLE_BYTES
