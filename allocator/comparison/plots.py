"""PNG plots of a comparison, drawn with matplotlib's Agg canvas (no pyplot, no global backend change).

* ``tensions.png`` — grouped bars of the tensions λF (N) per muscle and strategy, one panel per request
  (the primitive motions, like Fig. 7a of Kim, Imran & Yi 2020; drawn when the requests are labelled
  primitives or there are at most 12 requests). Negative tensions are drawn below zero, not clipped.
* ``residuals.png`` — empirical distribution of the residual norm (N·mm) per strategy.
* ``active_count.png`` — share of requests by number of active muscles, per strategy.
* ``attainable_set.png`` — the attainable torque set (N·mm) in 3-D and in three projections, with the
  requests drawn in it (inside ●, outside ×).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .attainable import attainable_set
from .comparison import Comparison

__all__ = ["write_plots", "plot_tensions", "plot_residuals", "plot_active_counts", "plot_attainable_set",
           "MAX_TENSION_PANELS"]

MAX_TENSION_PANELS = 12
_DPI = 110
_FLOOR = 1e-12  # residuals below this are drawn at it on the log axis
_AXES = ("x elevation", "y extorsion", "z adduction")


def _save(fig: Figure, path: Path) -> Path:
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=_DPI)
    return path


def _colours(k: int) -> list:
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    return [cmap(i % 10) for i in range(k)]


def plot_tensions(c: Comparison, path: Path) -> Path | None:
    """Grouped tension bars, one panel per request; ``None`` (nothing written) for large unlabelled sets."""
    N = len(c.requests)
    if N > MAX_TENSION_PANELS:
        return None
    labels = [lab or f"request {i}" for i, lab in enumerate(c.requests.label_list)]
    cols = min(3, N)
    rows = int(np.ceil(N / cols))
    fig = Figure(figsize=(4.6 * cols, 3.3 * rows + 0.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    strategies = c.labels
    width = 0.8 / len(strategies)
    x = np.arange(len(c.muscles))
    colours = _colours(len(strategies))
    ten = {s: c.tensions(s) for s in strategies}
    status = {s: c.rows_for(s)["status"] for s in strategies}
    for i in range(N):
        ax = axes[i]
        for k, s in enumerate(strategies):
            ax.bar(x + (k - (len(strategies) - 1) / 2) * width, ten[s][i], width, color=colours[k],
                   label=s, hatch=None if status[s][i] == "optimal" else "//", edgecolor="white", linewidth=0.3)
        ax.axhline(0.0, color="black", linewidth=0.6)
        T = c.requests.torques[i]
        ax.set_title(f"{labels[i]}  T = [{T[0]:.3g}, {T[1]:.3g}, {T[2]:.3g}] N·mm", fontsize=9)
        ax.set_xticks(x, c.muscles)
        ax.set_ylabel("tension λF (N)")
        ax.grid(axis="y", alpha=0.3)
    for ax in axes[N:]:
        ax.set_visible(False)
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="outside lower center", ncols=min(len(strategies), 4), fontsize=8,
               title="strategy (hatched: status not optimal)", title_fontsize=8)
    fig.suptitle(f"Muscle tensions per strategy · model {c.model.name} ({c.model.eye} eye)")
    return _save(fig, path)


def plot_residuals(c: Comparison, path: Path) -> Path:
    """Empirical CDF of the residual norm per strategy (log axis; values below 1e-12 at 1e-12)."""
    fig = Figure(figsize=(7.5, 4.6), layout="constrained")
    ax = fig.subplots()
    for k, (s, col) in enumerate(zip(c.labels, _colours(len(c.labels)))):
        r = np.maximum(c.rows_for(s)["residual_norm"], _FLOOR)
        ax.ecdf(r, color=col, label=s, linewidth=1.6, linestyle=("-", "--", ":", "-.")[k % 4])
    ax.set_xscale("log")
    ax.set_xlabel(f"residual torque norm (N·mm); values < {_FLOOR:g} drawn at {_FLOOR:g}")
    ax.set_ylabel("fraction of requests ≤ x")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"Residual torque distribution · {len(c.requests)} requests")
    return _save(fig, path)


def plot_active_counts(c: Comparison, path: Path) -> Path:
    """Share of requests by active-muscle count, grouped by strategy."""
    n = len(c.muscles)
    fig = Figure(figsize=(7.5, 4.2), layout="constrained")
    ax = fig.subplots()
    width = 0.8 / len(c.labels)
    x = np.arange(n + 1)
    for k, (s, col) in enumerate(zip(c.labels, _colours(len(c.labels)))):
        counts = Counter(c.rows_for(s)["active_count"].tolist())
        share = np.array([counts.get(j, 0) for j in x]) / len(c.requests)
        ax.bar(x + (k - (len(c.labels) - 1) / 2) * width, share, width, color=col, label=s)
    ax.set_xticks(x)
    ax.set_xlabel("active muscles (F > tolerance)")
    ax.set_ylabel("fraction of requests")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Active muscles per request")
    return _save(fig, path)


def plot_attainable_set(c: Comparison, path: Path) -> Path:
    """The attainable set at the requests' most common gaze, in 3-D and projected on the axis planes."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    from scipy.spatial import ConvexHull

    g = c.requests.gaze_array
    keys, counts = np.unique(g, axis=0, return_counts=True)
    h, v = keys[np.argmax(counts)]
    gaze = None if h == 0 and v == 0 else {"horizontal_deg": float(h), "vertical_deg": float(v)}
    S = attainable_set(c.model, gaze, lower=c.lower, upper=c.upper)
    T = c.requests.torques
    inside = c.attainable
    fig = Figure(figsize=(10, 8.6), layout="constrained")
    ax3 = fig.add_subplot(2, 2, 1, projection="3d")
    if S.faces:
        poly = Poly3DCollection([S.vertices[f] for f in S.faces], alpha=0.18, facecolor="tab:blue",
                                edgecolor="tab:blue", linewidth=0.4)
        ax3.add_collection3d(poly)
    ax3.scatter(*T[inside].T, s=8, color="tab:green", depthshade=False)
    if (~inside).any():
        ax3.scatter(*T[~inside].T, s=14, color="tab:red", marker="x", depthshade=False)
    lim = max(np.abs(S.vertices).max(), np.abs(T).max()) * 1.05
    for setter in (ax3.set_xlim, ax3.set_ylim, ax3.set_zlim):
        setter(-lim, lim)
    ax3.set_xlabel("Tx (N·mm)")
    ax3.set_ylabel("Ty (N·mm)")
    ax3.set_zlabel("Tz (N·mm)")
    ax3.set_title(f"volume {S.volume:.4g} (N·mm)³", fontsize=9)
    for k, (a, b) in enumerate(((0, 2), (0, 1), (1, 2))):
        ax = fig.add_subplot(2, 2, k + 2)
        P = S.vertices[:, [a, b]]
        if np.linalg.matrix_rank(P - P.mean(axis=0)) == 2:
            hull = ConvexHull(P)
            ax.fill(*P[hull.vertices].T, color="tab:blue", alpha=0.18, label="attainable set (projection)")
        ax.scatter(T[inside, a], T[inside, b], s=8, color="tab:green", label="inside")
        if (~inside).any():
            ax.scatter(T[~inside, a], T[~inside, b], s=14, color="tab:red", marker="x", label="outside")
        ax.set_xlabel(f"T{_AXES[a]} (N·mm)")
        ax.set_ylabel(f"T{_AXES[b]} (N·mm)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
        if k == 0:
            ax.legend(fontsize=8, loc="upper right")
    where = "primary position" if gaze is None else f"gaze h={h:+g}°, v={v:+g}°"
    note = "" if len(keys) == 1 else f"; {len(keys)} gazes, each request judged at its own"
    fig.suptitle(f"Attainable torque set · {where} · forces {S.lower.min():g}–{S.upper.max():g} N{note}\n"
                 f"{int(inside.sum())} requests inside, {int((~inside).sum())} outside")
    return _save(fig, path)


def write_plots(c: Comparison, out_dir: Path) -> list[Path]:
    """Every plot that applies; returns the paths written."""
    out = [plot_tensions(c, out_dir / "tensions.png"), plot_residuals(c, out_dir / "residuals.png"),
           plot_active_counts(c, out_dir / "active_count.png"), plot_attainable_set(c, out_dir / "attainable_set.png")]
    return [p for p in out if p is not None]
