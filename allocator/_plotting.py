"""Matplotlib helpers shared by the figure modules: the Agg backend, muscle colours, byte-stable PNGs.

Figures are written with the PNG ``Software`` text chunk removed (the Agg PNG writer adds no
timestamp), and the figure modules plot :func:`plotted` data — round-off removed as in
:mod:`allocator._rounding` — so that a figure's bytes depend only on its content and on the
matplotlib/freetype build that rasterised it. Without that, an off-axis rotation of 1e-16° (noise)
would be autoscaled into a different-looking curve on every run.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ._rounding import round_array

__all__ = ["pyplot", "muscle_color", "plotted", "save_png"]

_COLORS = {"LR": "tab:blue", "MR": "tab:orange", "SR": "tab:green", "IR": "tab:red", "SO": "tab:purple", "IO": "tab:brown"}
#: savefig metadata: ``None`` drops a key matplotlib would otherwise write.
PNG_METADATA = {"Software": None}


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def muscle_color(muscle: str, i: int) -> str:
    """A fixed colour per human muscle name, the default cycle for others (i: the muscle's position)."""
    return _COLORS.get(muscle, f"C{i % 10}")


def plotted(a: Any) -> np.ndarray:
    """Data as drawn: a float array with round-off removed (:func:`allocator._rounding.round_array`)."""
    return round_array(a)


def save_png(fig: Any, path: str | Path, dpi: int = 110) -> Path:
    """Write ``fig`` as a PNG without metadata, close it, and return the path (parents created)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=dpi, format="png", metadata=PNG_METADATA)
    pyplot().close(fig)
    return p
