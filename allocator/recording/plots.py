"""Figures of a processed recording (PNG, Agg, no metadata):

* ``gaze_velocity.png`` — gaze (adduction/elevation) and speed over the whole recording, excluded
  samples shaded, detected saccades marked;
* ``torques.png`` — the torque components' magnitudes over time;
* ``tensions.png`` — every muscle's tension over the whole recording;
* ``saccade_zoom.png`` — gaze, speed and tensions around the largest saccade (±150 ms);
* ``main_sequence.png`` — peak speed and peak agonist tension against amplitude.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .._plotting import muscle_color, pyplot, save_png
from ..dynamics.units import N_PER_GF

__all__ = ["plot_all"]


def _shade(ax: Any, t: np.ndarray, seg: np.ndarray) -> None:
    bad = seg < 0
    if not bad.any():
        return
    d = np.diff(np.concatenate([[0], bad.astype(np.int8), [0]]))
    for s, e in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)):
        ax.axvspan(t[s], t[e - 1], color="0.85", lw=0)


def plot_all(r: Any, out: Path) -> dict[str, Path]:
    plt = pyplot()
    t = r.times_s
    paths: dict[str, Path] = {}
    # Whole-recording traces of smooth quantities are drawn at ≤ 20 000 points (a stride); speed is drawn in full.
    k = max(1, t.size // 20000)
    speed = r.speed_deg_s
    fig, ax = plt.subplots(2, 1, figsize=(11, 5.5), sharex=True)
    _shade(ax[0], t, r.segment)
    _shade(ax[1], t, r.segment)
    ax[0].plot(t[::k], r.adduction_deg[::k], lw=0.7, label="adduction (h)")
    ax[0].plot(t[::k], r.elevation_deg[::k], lw=0.7, label="elevation (v)")
    ax[0].set_ylabel("gaze (deg)")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[1].plot(t, speed, lw=0.6, color="k")
    for s in r.saccades:
        ax[1].axvspan(s["start_s"], s["end_s"], color="tab:red", alpha=0.3, lw=0)
    ax[1].set_ylabel("|ω| (deg/s)")
    ax[1].set_xlabel("time (s); grey: excluded (blinks, gaps, margins); red: detected saccades")
    fig.suptitle(f"{r.recording.source.get('name', '')} · {r.recording.eye} eye · {len(r.segments)} segments")
    paths["gaze_velocity.png"] = save_png(fig, out / "gaze_velocity.png")

    fig, ax = plt.subplots(figsize=(11, 4))
    for name, arr in r.torques.items():
        ax.plot(t[::k], np.linalg.norm(arr[::k], axis=1), lw=0.6, label=name)
    ax.set_yscale("log")
    ax.set_ylabel("|torque| (N·mm)")
    ax.set_xlabel("time (s)")
    ax.legend(fontsize=8, ncol=3, loc="upper right")
    paths["torques.png"] = save_png(fig, out / "torques.png")

    fig, ax = plt.subplots(figsize=(11, 4))
    for i, m in enumerate(r.muscles):
        ax.plot(t[::k], r.tensions_N[::k, i] / N_PER_GF, lw=0.6, color=muscle_color(m, i), label=m)
    ax.set_ylabel("tension (g)")
    ax.set_xlabel("time (s)")
    ax.legend(fontsize=8, ncol=6, loc="upper right")
    paths["tensions.png"] = save_png(fig, out / "tensions.png")

    if r.saccades:
        s = max(r.saccades, key=lambda x: x["amplitude_deg"])
        lo, hi = s["start_s"] - 0.15, s["end_s"] + 0.15
        k = (t >= lo) & (t <= hi)
        fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
        ax[0].plot(t[k], r.adduction_deg[k], label="h")
        ax[0].plot(t[k], r.elevation_deg[k], label="v")
        ax[0].set_ylabel("gaze (deg)")
        ax[0].legend(fontsize=8, loc="upper right")
        ax[1].plot(t[k], speed[k], color="k")
        ax[1].set_ylabel("|ω| (deg/s)")
        for i, m in enumerate(r.muscles):
            ax[2].plot(t[k], r.tensions_N[k, i] / N_PER_GF, color=muscle_color(m, i), label=m)
        ax[2].set_ylabel("tension (g)")
        ax[2].set_xlabel("time (s)")
        ax[2].legend(fontsize=8, ncol=6, loc="upper right")
        fig.suptitle(f"largest saccade: {s['amplitude_deg']:.1f}°, peak {s['peak_speed_deg_s']:.0f} deg/s")
        paths["saccade_zoom.png"] = save_png(fig, out / "saccade_zoom.png")

        amp = np.array([x["amplitude_deg"] for x in r.saccades])
        pk = np.array([x["peak_speed_deg_s"] for x in r.saccades])
        ten = np.array([x.get("peak_agonist_tension_N", np.nan) for x in r.saccades]) / N_PER_GF
        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
        ax[0].scatter(amp, pk, s=10)
        ax[0].set_xlabel("amplitude (deg)")
        ax[0].set_ylabel("peak speed (deg/s)")
        ax[1].scatter(amp, ten, s=10, color="tab:red")
        ax[1].set_xlabel("amplitude (deg)")
        ax[1].set_ylabel("peak agonist tension (g)")
        fig.suptitle("main sequence")
        paths["main_sequence.png"] = save_png(fig, out / "main_sequence.png")
    return paths
