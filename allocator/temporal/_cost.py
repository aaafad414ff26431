"""What a sequence costs, for a server's budget: seconds per step from the strategy's per-row cost.

* causal: the stateless batch's per-row cost × :data:`CAUSAL_FACTOR` (the compiled loop is one row
  solve per step plus the box; unattainable steps take the engine's full solve, as in a batch);
* whole: :data:`WHOLE_STEP_S` per step on top (the sparse interior-point solve; measured 0.75–3 ms
  per step on a loaded 2-core machine, 1 000–10 000 steps, six muscles, every limit on; it grows a
  little faster than linearly).
"""

from __future__ import annotations

from typing import Any

__all__ = ["sequence_step_s", "CAUSAL_FACTOR", "WHOLE_STEP_S"]

CAUSAL_FACTOR = 1.5
WHOLE_STEP_S = 3e-3


def sequence_step_s(per_row_s: float, horizon: Any = "causal", strategy: Any = None) -> float:
    """CPU seconds per step of a sequence whose strategy costs ``per_row_s`` per stateless row."""
    if horizon == "whole":
        return per_row_s + WHOLE_STEP_S
    return per_row_s * CAUSAL_FACTOR
