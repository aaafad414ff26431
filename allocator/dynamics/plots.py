"""PNG figures (matplotlib, Agg backend: no display needed). Units on every axis."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .physiology import HillParameters, active_force_length, passive_force_length

__all__ = ["plot_simulation", "plot_groups", "plot_hold", "plot_drift", "plot_curves"]

_COLORS = {"LR": "tab:blue", "MR": "tab:orange", "SR": "tab:green", "IR": "tab:red", "SO": "tab:purple", "IO": "tab:brown"}


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _color(m: str, i: int) -> str:
    return _COLORS.get(m, f"C{i % 10}")


def plot_simulation(result: Any, path: str | Path, title: str | None = None) -> Path:
    """Six panels: tensions, muscle length changes (Fig. 7b), off-axis rotation; each muscle's torque
    about x, y, z with their sum (Figs 8, 10, 12)."""
    plt = _plt()
    t = result.times
    ts = t[:-1]
    fig, ax = plt.subplots(2, 3, figsize=(14, 7.5), constrained_layout=True)
    for i, m in enumerate(result.muscles):
        c = _color(m, i)
        ax[0, 0].plot(ts, result.tensions_N[:, i], color=c, label=m)
        ax[0, 1].plot(t, result.length_change_mm[:, i], color=c, label=m)
        for j in range(3):
            ax[1, j].plot(ts, result.muscle_torque_n_mm[:, i, j], color=c, label=m)
    for j, a in enumerate("xyz"):
        ax[1, j].plot(ts, result.muscle_torque_n_mm[:, :, j].sum(axis=1), "k--", lw=1.5, label="sum")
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
            ax[0, 2].plot(t, result.off_axis_deg[:, j], label=f"off-axis {a}")
        ax[0, 2].set_title("rotation about the other axes (accumulated)")
    else:
        ax[0, 2].plot(t, result.tracking_error_deg, label="tracking error")
        ax[0, 2].set_title("tracking error")
    ax[0, 2].set_ylabel("angle (deg)")
    for a in ax[0]:
        a.set_xlabel("time (s)")
        a.legend(fontsize=8)
    ax[1, 0].legend(fontsize=8)
    fig.suptitle(title or f"{result.trajectory['name']} — {result.strategy} {result.options or ''}")
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p


def plot_groups(motions: dict[str, Any], muscles: tuple[str, ...], path: str | Path) -> Path:
    """Table 4 group forces (Eq. 9) per primitive motion; negative (pushing) forces in red."""
    plt = _plt()
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), constrained_layout=True)
    for a, (mo, data) in zip(axes.ravel(), motions.items()):
        f = np.array([data["table4"]["forces"][m] for m in muscles])
        colors = ["tab:red" if v < -1e-9 else ("0.75" if m in data["table4"]["muscles_off"] else "tab:blue")
                  for m, v in zip(muscles, f)]
        a.bar(muscles, f, color=colors)
        a.axhline(0, color="k", lw=0.6)
        a.set_title(f"{mo}: {'+'.join(data['table4']['muscles_on'])} → {data['table4']['status']}")
        a.set_ylabel("force F (N) for 1 N·mm")
    fig.suptitle("Table 4 groups through Eq. 9 (pseudo-inverse with augmentation), primary position")
    p = Path(path)
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p


def plot_hold(gazes_deg: np.ndarray, holds: list[Any], path: str | Path, label: str = "horizontal gaze (deg, + adduction)") -> Path:
    """Total and passive tensions holding each gaze."""
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5), constrained_layout=True)
    muscles = holds[0].muscles
    tot = np.array([h.tensions for h in holds])
    pas = np.array([h.passive_tensions for h in holds])
    for i, m in enumerate(muscles):
        c = _color(m, i)
        ax[0].plot(gazes_deg, tot[:, i], color=c, label=m)
        ax[0].plot(gazes_deg, pas[:, i], color=c, ls=":", lw=1)
    ax[0].set_xlabel(label)
    ax[0].set_ylabel("tension (N); dotted: passive part")
    ax[0].set_title("tensions holding the gaze")
    ax[0].legend(fontsize=8)
    tq = np.array([h.torque for h in holds])
    pt = np.array([h.passive_torque for h in holds])
    for j, a in enumerate("xyz"):
        ax[1].plot(gazes_deg, tq[:, j], label=f"hold torque {a}")
        ax[1].plot(gazes_deg, pt[:, j], ls=":", label=f"passive muscle torque {a}")
    ax[1].set_xlabel(label)
    ax[1].set_ylabel("torque (N·mm)")
    ax[1].set_title("net hold torque kφ and passive muscle torque")
    ax[1].legend(fontsize=7)
    p = Path(path)
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p


def plot_drift(results: dict[str, Any], path: str | Path, component: int = 2) -> Path:
    """Accumulated off-axis rotation about one head axis (default z) for several simulations."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4.2), constrained_layout=True)
    for label, r in results.items():
        ax.plot(r.times, r.off_axis_deg[:, component], label=label)
    ax.axhline(0, color="0.6", lw=0.5)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"rotation about {'xyz'[component]} (deg)")
    ax.set_title("off-axis drift during Depression")
    ax.legend(fontsize=8)
    p = Path(path)
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p


def plot_curves(path: str | Path, params: HillParameters | None = None) -> Path:
    """The Thelen 2003 force–length curves used by the physiology option."""
    plt = _plt()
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
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
