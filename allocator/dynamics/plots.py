"""The figure of a :class:`~allocator.dynamics.simulate.SimulationResult` (``eye-alloc simulate`` writes it;
the reproduction report uses it too). PNG via :mod:`allocator._plotting`; units on every axis."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .._plotting import muscle_color, plotted, pyplot, save_png

__all__ = ["plot_simulation"]


def plot_simulation(result: Any, path: str | Path, title: str | None = None) -> Path:
    """Six panels: tensions, muscle length changes (Fig. 7b), off-axis rotation; each muscle's torque
    about x, y, z with their sum (Figs 8, 10, 12). Legends sit outside the panels, never over the data:
    one for the muscles (and the sum) right of the figure, the off-axis panel's right of that panel."""
    plt = pyplot()
    t = result.times
    ts = t[:-1]
    fig, ax = plt.subplots(2, 3, figsize=(14, 7.5), constrained_layout=True)
    for i, m in enumerate(result.muscles):
        c = muscle_color(m, i)
        ax[0, 0].plot(ts, plotted(result.tensions_N[:, i]), color=c, label=m)
        ax[0, 1].plot(t, plotted(result.length_change_mm[:, i]), color=c, label=m)
        for j in range(3):
            ax[1, j].plot(ts, plotted(result.muscle_torque_n_mm[:, i, j]), color=c, label=m)
    for j, a in enumerate("xyz"):
        ax[1, j].plot(ts, plotted(result.muscle_torque_n_mm[:, :, j].sum(axis=1)), "k--", lw=1.5, label="sum")
        ax[1, j].set_title(f"muscle torques about {a}")
        ax[1, j].set_ylabel("torque (N·mm)")
        ax[1, j].set_xlabel("time (s)")
        ax[1, j].axhline(0, color="0.6", lw=0.5)
    ax[0, 0].set_title("tensions (active + passive)")
    ax[0, 0].set_ylabel("tension (N)")
    ax[0, 0].axhline(0, color="0.6", lw=0.5)
    ax[0, 1].set_title("muscle length change from start")
    ax[0, 1].set_ylabel("Δ length (mm)")
    if result.axis is not None:
        for j, a in enumerate("xyz"):
            ax[0, 2].plot(t, plotted(result.off_axis_deg[:, j]), label=f"off-axis {a}")
        ax[0, 2].set_title("rotation about the other axes (accumulated)")
    else:
        ax[0, 2].plot(t, plotted(result.tracking_error_deg), label="tracking error")
        ax[0, 2].set_title("tracking error")
    ax[0, 2].set_ylabel("angle (deg)")
    for a in ax[0]:
        a.set_xlabel("time (s)")
    ax[0, 2].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    handles, labels = ax[1, 0].get_legend_handles_labels()
    fig.legend(handles, ["sum of the muscles' torques" if lab == "sum" else lab for lab in labels],
               loc="outside right center", fontsize=8, title="muscle", title_fontsize=8)
    fig.suptitle(title or f"{result.trajectory['name']} — {result.strategy} {result.options or ''}")
    return save_png(fig, path)
