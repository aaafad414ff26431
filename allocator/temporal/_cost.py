"""What a sequence costs, for a server's budget: the strategy's own declaration
(:meth:`allocator.formulations.Strategy.cost` for the same rows as a stateless batch) turned into the
sequence's.

* causal: the batch's CPU × :data:`CAUSAL_FACTOR` (the compiled loop is one row solve per step plus
  the box; unattainable steps take the engine's full solve, as in a batch) and its memory plus the
  per-step state and labels (:data:`STEP_BYTES` per muscle);
* whole: :data:`WHOLE_STEP_S` per step on top (the sparse interior-point solve; measured 0.75–3 ms
  per step on a loaded 2-core machine, 1 000–10 000 steps, six muscles, every limit on; it grows a
  little faster than linearly) and :data:`WHOLE_STEP_BYTES` per step and muscle for the sparse
  banded KKT system and its factor.
"""

from __future__ import annotations

from typing import Any

__all__ = ["sequence_cost", "CAUSAL_FACTOR", "WHOLE_STEP_S", "STEP_BYTES", "WHOLE_STEP_BYTES"]

CAUSAL_FACTOR = 1.5
WHOLE_STEP_S = 3e-3
#: Per step and muscle, bytes: the previous forces, the box, the limit labels.
STEP_BYTES = 256
#: Per step and muscle, bytes, for the whole horizon's sparse KKT matrix and its factor (an upper estimate).
WHOLE_STEP_BYTES = 4096


def sequence_cost(cpu_s: float, peak_bytes: int, steps: int, muscles: int, horizon: Any = "causal") -> tuple[float, int]:
    """(CPU s, peak bytes) of a sequence of ``steps`` steps on ``muscles`` muscles whose strategy
    declares ``cpu_s`` and ``peak_bytes`` for the same rows solved as a stateless batch."""
    steps, muscles = max(1, int(steps)), max(1, int(muscles))
    if horizon == "whole":
        return cpu_s + steps * WHOLE_STEP_S * (muscles / 6.0), peak_bytes + steps * muscles * WHOLE_STEP_BYTES
    return cpu_s * CAUSAL_FACTOR, peak_bytes + steps * muscles * STEP_BYTES
