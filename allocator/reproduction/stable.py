"""Text and JSON of the reproduction, byte-stable from run to run on one platform.

The digits that differ between reruns are round-off (see :mod:`allocator._rounding`), not results;
writing them would make every rerun a diff. So:

* text: a magnitude below :data:`~allocator._rounding.ROUND_OFF` prints as ``<1e-12`` (:func:`small`);
* JSON: every float goes through :func:`~allocator._rounding.round_float` (10 significant digits, 0.0
  below 1e-12) and wall-clock timing keys (:data:`TIMING_KEYS`) are dropped (:func:`stable_json`);
* figures plot rounded data the same way (:mod:`allocator._plotting`) and carry no metadata.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._rounding import ROUND_OFF, round_float

__all__ = ["TIMING_KEYS", "small", "stable_json"]

#: Keys whose values are wall-clock times (machine-dependent): left out of the JSON files.
TIMING_KEYS = ("solve_time_s", "solve_time_ms")


def small(x: float, spec: str = ".1e") -> str:
    """``format(x, spec)``, or ``<1e-12`` when ``|x|`` is below ``ROUND_OFF`` (round-off, not a value)."""
    x = float(x)
    if math.isfinite(x) and abs(x) < ROUND_OFF:
        return f"<{ROUND_OFF:.0e}"
    return format(x, spec)


def stable_json(v: Any) -> Any:
    """JSON-ready copy: floats rounded, numpy → Python, timing keys dropped."""
    if isinstance(v, np.ndarray):
        return stable_json(v.tolist())
    if isinstance(v, dict):
        return {str(k): stable_json(x) for k, x in v.items() if k not in TIMING_KEYS}
    if isinstance(v, (list, tuple)):
        return [stable_json(x) for x in v]
    if isinstance(v, np.generic):
        return stable_json(v.item())
    if isinstance(v, float):
        return round_float(v)
    return v
