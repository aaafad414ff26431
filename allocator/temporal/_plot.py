"""The force-history figure: a sequence's forces with and without its temporal settings, muscles as
lines, the steps where a rate or activation limit binds marked."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._plotting import muscle_color, plotted, pyplot, save_png

__all__ = ["plot_force_histories"]


def plot_force_histories(without, with_, path: str | Path, title: str = "") -> Path:
    """Write ``path`` (PNG): ``without`` (a :class:`~allocator.temporal.SequenceResult` of the same
    samples, e.g. ρ = 0 and no limits) dashed, ``with_`` solid, dots where ``with_`` is held by a rate or
    activation limit; x is the samples' time (ms) when known, else the sample index."""
    plt = pyplot()
    x = np.arange(len(with_)) if with_.times_s is None else with_.times_s * 1e3
    fig, ax = plt.subplots(figsize=(8, 4.2))
    limited = with_.limited["rate"] | with_.limited["activation"]
    for i, m in enumerate(with_.muscles):
        c = muscle_color(m, i)
        ax.plot(x, plotted(with_.forces[:, i]), lw=2, color=c, label=m)
        ax.plot(x, plotted(without.forces[:, i]), lw=0.8, ls="--", color=c)
        k = limited[:, i]
        ax.plot(x[k], plotted(with_.forces[k, i]), ".", ms=4, color=c)
    ax.set_xlabel("time (ms)" if with_.times_s is not None else "sample")
    ax.set_ylabel("LR-equivalent force (N)")
    ax.set_title(title or "force histories: without (dashed) and with (solid) the temporal settings; dots = limited",
                 fontsize=8)
    ax.legend(ncol=min(6, len(with_.muscles)), fontsize=8)
    fig.tight_layout()
    return save_png(fig, path)
