"""What a sequence costs, for a server's budget: the strategy's own declaration
(:meth:`allocator.formulations.Strategy.cost` for the same rows as a stateless batch) turned into the
sequence's.

* causal: the batch's CPU × :data:`CAUSAL_FACTOR` (the compiled loop is one row solve per step plus
  the box; unattainable steps take the engine's full solve, as in a batch) and its memory plus the
  per-step state and labels (:data:`STEP_BYTES` per muscle);
* whole: per step :data:`WHOLE_STEP_S` × (1 + steps / :data:`WHOLE_GROWTH_STEPS`) × muscles/6 on top
  (the sparse interior-point solve grows faster than linearly) and :data:`WHOLE_STEP_BYTES` per step
  and muscle for the sparse banded KKT system and its factor. Measured (issue 21 audit: a fresh
  process, CPU by ``time.process_time``, peak by the growth of ``ru_maxrss``; 2-core machine at load
  average 8; six muscles, smoothing 1, rate limit 25 N/s, activation "upat"): the saccade sequence of
  ``tests/allocator/temporal/sequences.py`` 3.0 ms CPU per step and 6.4 kB per step and muscle at
  2 000 steps, 5.0 ms and 6.3 kB at 10 000; the pursuit 0.25–0.34 ms and 5.6–5.7 kB at 1 000–20 000.
  Priced 4.8 ms and 8.0 ms per step at 2 000 and 10 000 steps, 10 kB per step and muscle. (The
  former 3 ms flat and 4 kB were below the measured saccade at 10 000 steps.)
"""

from __future__ import annotations

from typing import Any

__all__ = ["sequence_cost", "CAUSAL_FACTOR", "WHOLE_STEP_S", "WHOLE_GROWTH_STEPS", "STEP_BYTES",
           "WHOLE_STEP_BYTES"]

CAUSAL_FACTOR = 1.5
WHOLE_STEP_S = 4e-3
#: Steps over which the whole horizon's per-step time doubles (its superlinear growth).
WHOLE_GROWTH_STEPS = 10_000
#: Per step and muscle, bytes: the previous forces, the box, the limit labels.
STEP_BYTES = 256
#: Per step and muscle, bytes, for the whole horizon's sparse KKT matrix and its factor (an upper estimate).
WHOLE_STEP_BYTES = 10_240


def sequence_cost(cpu_s: float, peak_bytes: int, steps: int, muscles: int, horizon: Any = "causal") -> tuple[float, int]:
    """(CPU s, peak bytes) of a sequence of ``steps`` steps on ``muscles`` muscles whose strategy
    declares ``cpu_s`` and ``peak_bytes`` for the same rows solved as a stateless batch."""
    steps, muscles = max(1, int(steps)), max(1, int(muscles))
    if horizon == "whole":
        per_step = WHOLE_STEP_S * (1.0 + steps / WHOLE_GROWTH_STEPS) * (muscles / 6.0)
        return cpu_s + steps * per_step, peak_bytes + steps * muscles * WHOLE_STEP_BYTES
    return cpu_s * CAUSAL_FACTOR, peak_bytes + steps * muscles * STEP_BYTES
