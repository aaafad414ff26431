"""Rounding away floating-point round-off, for files that must be byte-stable across reruns.

Two runs of the same computation can differ in the last bits (the order of floating-point sums in
BLAS and in the engine's threads is not fixed): a residual of 2.3e-16 N·mm in one run is 1.9e-16 in
the next. Written files (the reproduction report, its JSON and figures) round those digits away:

* a magnitude below :data:`ROUND_OFF` becomes 0 — absolute, in the units of the quantity (N, N·mm,
  deg, rad, s), whose meaningful values in this project are above 1e-9 while double-precision noise on
  them is below 1e-14;
* otherwise a float keeps :data:`SIGNIFICANT` significant digits.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["ROUND_OFF", "SIGNIFICANT", "round_float", "round_array"]

#: Magnitudes below this (N, N·mm, deg, rad, s) are round-off.
ROUND_OFF = 1e-12
#: Significant digits kept.
SIGNIFICANT = 10


def round_float(x: float) -> float:
    """x with :data:`SIGNIFICANT` significant digits, 0.0 below :data:`ROUND_OFF`; NaN/inf unchanged."""
    x = float(x)
    if not math.isfinite(x):
        return x
    if abs(x) < ROUND_OFF:  # includes -0.0, whose sign is round-off noise too
        return 0.0
    return float(f"{x:.{SIGNIFICANT}g}")


def round_array(a: Any) -> np.ndarray:
    """:func:`round_float` elementwise; returns a float array of the same shape."""
    arr = np.asarray(a, dtype=float)
    out = np.where(np.abs(arr) < ROUND_OFF, 0.0, arr)
    finite = np.isfinite(out) & (out != 0.0)
    if finite.any():
        mag = np.floor(np.log10(np.abs(out[finite])))
        scale = 10.0 ** (SIGNIFICANT - 1 - mag)
        out[finite] = np.round(out[finite] * scale) / scale
    return out
