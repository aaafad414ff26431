"""The reproduction report's own figures (Table 4 groups, gaze holding, drift, force–length curves).
PNG via :mod:`allocator._plotting`; units on every axis. The simulation panels are
:func:`allocator.dynamics.plots.plot_simulation`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .._plotting import muscle_color, plotted, pyplot, save_png
from ..dynamics.physiology import HillParameters, active_force_length, passive_force_length

__all__ = ["plot_groups", "plot_hold", "plot_drift", "plot_curves"]


def plot_groups(motions: dict[str, Any], muscles: tuple[str, ...], path: str | Path) -> Path:
    """Table 4 group forces (Eq. 9) per primitive motion; negative (pushing) forces in red."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), constrained_layout=True)
    for a, (mo, data) in zip(axes.ravel(), motions.items()):
        f = plotted([data["table4"]["forces"][m] for m in muscles])
        colors = ["tab:red" if v < -1e-9 else ("0.75" if m in data["table4"]["muscles_off"] else "tab:blue")
                  for m, v in zip(muscles, f)]
        a.bar(muscles, f, color=colors)
        a.axhline(0, color="k", lw=0.6)
        a.set_title(f"{mo}: {'+'.join(data['table4']['muscles_on'])} → {data['table4']['status']}")
        a.set_ylabel("force F (N) for 1 N·mm")
    fig.suptitle("Table 4 groups through Eq. 9 (pseudo-inverse with augmentation), primary position")
    return save_png(fig, path)


def plot_hold(gazes_deg: np.ndarray, holds: list[Any], path: str | Path, label: str = "horizontal gaze (deg, + adduction)") -> Path:
    """Total and passive tensions holding each gaze."""
    plt = pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5), constrained_layout=True)
    muscles = holds[0].muscles
    tot = plotted([h.tensions for h in holds])
    pas = plotted([h.passive_tensions for h in holds])
    for i, m in enumerate(muscles):
        c = muscle_color(m, i)
        ax[0].plot(gazes_deg, tot[:, i], color=c, label=m)
        ax[0].plot(gazes_deg, pas[:, i], color=c, ls=":", lw=1)
    ax[0].set_xlabel(label)
    ax[0].set_ylabel("tension (N); dotted: passive part")
    ax[0].set_title("tensions holding the gaze")
    ax[0].legend(fontsize=8)
    tq = plotted([h.torque for h in holds])
    pt = plotted([h.passive_torque for h in holds])
    for j, a in enumerate("xyz"):
        ax[1].plot(gazes_deg, tq[:, j], label=f"hold torque {a}")
        ax[1].plot(gazes_deg, pt[:, j], ls=":", label=f"passive muscle torque {a}")
    ax[1].set_xlabel(label)
    ax[1].set_ylabel("torque (N·mm)")
    ax[1].set_title("net hold torque kφ and passive muscle torque")
    ax[1].legend(fontsize=7)
    return save_png(fig, path)


def plot_drift(results: dict[str, Any], path: str | Path, component: int = 2) -> Path:
    """Accumulated off-axis rotation about one head axis (default z) for several simulations."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2), constrained_layout=True)
    for label, r in results.items():
        ax.plot(r.times, plotted(r.off_axis_deg[:, component]), label=label)
    ax.axhline(0, color="0.6", lw=0.5)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"rotation about {'xyz'[component]} (deg)")
    ax.set_title("off-axis drift during Depression")
    ax.legend(fontsize=8)
    return save_png(fig, path)


def plot_curves(path: str | Path, params: HillParameters | None = None) -> Path:
    """The Thelen 2003 force–length curves used by the physiology option."""
    plt = pyplot()
    p_ = params or HillParameters()
    x = np.linspace(0.4, 1.7, 400)
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    ax.plot(x, active_force_length(x, p_.active_width), label=f"active f_L (γ = {p_.active_width})")
    ax.plot(x, passive_force_length(x, p_.passive_shape, p_.passive_strain),
            label=f"passive f_PE (k_PE = {p_.passive_shape}, ε₀ = {p_.passive_strain})")
    ax.set_xlabel("normalised fibre length l̃ = 1 + (L − L_rest)/L_opt")
    ax.set_ylabel("force / maximum isometric force")
    ax.set_ylim(0, 1.6)
    ax.legend(fontsize=8)
    ax.set_title("Thelen 2003 force–length curves")
    return save_png(fig, path)
