"""PNG plots of a comparison, drawn with matplotlib's Agg canvas (no pyplot, no global backend change).

* ``tensions.png`` — up to 12 requests (e.g. the primitive motions, like Fig. 7a of Kim, Imran & Yi
  2020): grouped bars of the tensions λF (N) per muscle and strategy, one panel per request. More
  requests: the distribution of each muscle's tension per strategy (a box per muscle and strategy:
  median, quartiles, whiskers at the 5th and 95th percentiles, mean ◆), which is what a run of
  thousands of torques is read for. Negative tensions are drawn below zero, not clipped.
* ``residuals.png`` — empirical distribution of the residual norm (N·mm) per strategy. Strategies
  whose curves coincide (the same residuals, as often for the QP backends) stay visible: earlier
  strategies are drawn wider underneath, each with its own dash and marker, and the legend names
  the strategies each one coincides with.
* ``active_count.png`` — share of requests by number of active muscles, per strategy.
* ``attainable_set.png`` — the attainable torque set (N·mm) at one gaze (``gaze``; default primary
  position, said in the title) in 3-D and in three projections, with the requests *at that gaze*
  drawn in it (inside ●, outside ×); and, in a panel of its own, every request's margin (N·mm,
  signed distance to the boundary of the set at the request's own gaze; > 0 inside), so that
  requests at other gazes are judged against their own set and not against the picture. Beyond
  :data:`DENSE_POINTS` requests markers would hide the set: the 3-D view draws a fixed sample, the
  projections the requests' density (hexagons, log colour scale, with a colour bar) under the set's
  outline with the share outside as a number, and the margins become a histogram.

Axes are named anatomically (+x elevation, +y extorsion / intorsion, +z adduction / abduction for a
right / left eye: the head frame of ``docs/model-and-frame.md``).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any, Callable

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .._errors import GazeError
from .._gaze import normalise_gaze
from .attainable import attainable_set
from .comparison import Comparison

__all__ = ["write_plots", "plot_tensions", "plot_tension_distributions", "plot_residuals", "plot_active_counts",
           "plot_attainable_set", "axis_names", "MAX_TENSION_PANELS", "DENSE_POINTS"]

MAX_TENSION_PANELS = 12
#: Above this many requests (at the drawn gaze, or in all for the margins) ``attainable_set.png`` draws a
#: fixed sample in 3-D, hexagon densities with the outside share in the projections, a histogram of margins.
DENSE_POINTS = 2000
_DPI = 110
_FLOOR = 1e-12  # residuals below this are drawn at it on the log axis
_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
_DASHES = ("-", "--", ":", "-.", (0, (5, 1, 1, 1)), (0, (1, 1)), (0, (8, 2)), (0, (3, 1, 1, 1, 1, 1)))


def axis_names(eye: str) -> tuple[str, str, str]:
    """Anatomical meaning of +x, +y, +z torque (head frame) for ``eye``."""
    return ("x elevation", "y extorsion" if eye == "right" else "y intorsion",
            "z adduction" if eye == "right" else "z abduction")


def _save(fig: Figure, path: Path) -> Path:
    """Write the PNG; its title (the figure's suptitle, else the first axes' title) also goes into the
    file's ``Title`` text chunk, so a reader (or a test) can tell what was drawn without looking."""
    FigureCanvasAgg(fig)
    title = fig._suptitle.get_text() if fig._suptitle is not None else (fig.axes[0].get_title() if fig.axes else "")
    fig.savefig(path, dpi=_DPI, metadata={"Title": title, "Software": "eye-muscle-allocator (matplotlib Agg)"})
    return path


def _colours(k: int) -> list:
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    return [cmap(i % 10) for i in range(k)]


def plot_tensions(c: Comparison, path: Path) -> Path:
    """Up to :data:`MAX_TENSION_PANELS` requests: grouped bars, one panel per request; more: the
    distribution of each muscle's tension per strategy (:func:`plot_tension_distributions`)."""
    if len(c.requests) > MAX_TENSION_PANELS:
        return plot_tension_distributions(c, path)
    N = len(c.requests)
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
    gazes = c.requests.gaze_array  # (N, 2) Fick h, v (deg): each panel names its request's gaze
    for i in range(N):
        ax = axes[i]
        for k, s in enumerate(strategies):
            ax.bar(x + (k - (len(strategies) - 1) / 2) * width, ten[s][i], width, color=colours[k],
                   label=s, hatch=None if status[s][i] == "optimal" else "//", edgecolor="white", linewidth=0.3)
        ax.axhline(0.0, color="black", linewidth=0.6)
        T = c.requests.torques[i]
        h, v = gazes[i]
        ax.set_title(f"{labels[i]}  T = [{T[0]:.3g}, {T[1]:.3g}, {T[2]:.3g}] N·mm\n"
                     f"gaze h = {h:+g}°, v = {v:+g}°", fontsize=9)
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


def plot_tension_distributions(c: Comparison, path: Path) -> Path:
    """A box per muscle and strategy over all requests: median line, quartile box, whiskers at the 5th
    and 95th percentiles (no outlier dots: with 10⁵ requests they would be a smear), mean ◆."""
    from matplotlib.patches import Patch

    strategies = c.labels
    K, n, N = len(strategies), len(c.muscles), len(c.requests)
    width = 0.8 / K
    colours = _colours(K)
    fig = Figure(figsize=(min(16.0, max(8.0, 2.0 + n * (0.45 * K + 0.4))), 5.2), layout="constrained")
    ax = fig.subplots()
    x = np.arange(n)
    for k, s in enumerate(strategies):
        ten = c.tensions(s)  # (N, n) N
        pos = x + (k - (K - 1) / 2) * width
        bp = ax.boxplot([ten[:, j] for j in range(n)], positions=pos, widths=width * 0.85, whis=(5, 95),
                        showfliers=False, showmeans=True, patch_artist=True, manage_ticks=False,
                        meanprops={"marker": "D", "markersize": 3.5, "markerfacecolor": "black",
                                   "markeredgecolor": "black"},
                        medianprops={"color": "black", "linewidth": 1.0})
        for box in bp["boxes"]:
            box.set_facecolor(colours[k])
            box.set_alpha(0.75)
    ax.axhline(0.0, color="black", linewidth=0.6)
    ax.set_xticks(x, c.muscles)
    ax.set_xlabel("muscle")
    ax.set_ylabel("tension λF (N)")
    ax.grid(axis="y", alpha=0.3)
    # Below the axes, not over the boxes.
    fig.legend([Patch(facecolor=col, alpha=0.75) for col in colours], strategies, fontsize=8,
               loc="outside lower center", ncols=min(K, 4), title="strategy", title_fontsize=8)
    n_gazes = len(np.unique(c.requests.gaze_array, axis=0))
    fig.suptitle(f"Tension distribution per muscle over {N} requests at {n_gazes} gaze{'s' if n_gazes != 1 else ''}"
                 f" · model {c.model.name} ({c.model.eye} eye)\n"
                 "box: quartiles and median · whiskers: 5th–95th percentile · ◆ mean", fontsize=10)
    return _save(fig, path)


def plot_residuals(c: Comparison, path: Path) -> Path:
    """Residual norm per strategy (log axis; values below 1e-12 at 1e-12), in two views: the empirical
    CDFs (top) and one row per strategy with every request's residual as a dot over a box (bottom).
    Strategies that coincide stay visible: in the rows each has its own line; in the CDFs earlier
    strategies are drawn wider underneath with their own dash and marker, and the legend names the
    strategy each one coincides with."""
    K = len(c.labels)
    fig = Figure(figsize=(8.0, 5.0 + 0.45 * K), layout="constrained")
    ax, axr = fig.subplots(2, 1, height_ratios=(1.4, 0.35 + 0.2 * K))
    curves = {s: np.sort(np.maximum(c.rows_for(s)["residual_norm"], _FLOOR)) for s in c.labels}
    colours = _colours(K)
    rng = np.random.default_rng(0)  # fixed jitter: the same picture on every run
    for k, (s, col) in enumerate(zip(c.labels, colours)):
        r = curves[s]
        same = next((o for o in c.labels[:k] if np.allclose(curves[o], r, rtol=1e-6, atol=0.0)), None)
        label = s + (f"  (coincides with {same})" if same else "")
        # Earlier strategies wider and beneath, so a later one drawn on top leaves them showing.
        ax.ecdf(r, color=col, label=label, linewidth=1.4 + 2.4 * (K - 1 - k) / max(1, K - 1),
                linestyle=_DASHES[k % len(_DASHES)], alpha=0.9, zorder=2 + k)
        # Markers at quantiles staggered per strategy, so even identical curves show every strategy.
        q = (np.arange(1, 6) - 0.5 + k / max(1, K)) / 5
        idx = np.clip((q * r.size).astype(int), 0, r.size - 1)
        ax.plot(r[idx], (idx + 1) / r.size, linestyle="none", marker=_MARKERS[k % len(_MARKERS)], color=col,
                markersize=5, markeredgecolor="white", markeredgewidth=0.5, zorder=20 + k)
        y = K - 1 - k
        axr.boxplot([r], positions=[y], orientation="horizontal", widths=0.6, whis=(5, 95), showfliers=False,
                    manage_ticks=False, medianprops={"color": col, "linewidth": 1.5})
        axr.scatter(r, y + rng.uniform(-0.25, 0.25, r.size), s=4 if r.size > 2000 else 9, color=col, alpha=0.6,
                    marker=_MARKERS[k % len(_MARKERS)], linewidths=0, rasterized=r.size > 2000, zorder=3)
    for a in (ax, axr):
        a.set_xscale("log")
        a.grid(alpha=0.3)
    lo = min(float(r.min()) for r in curves.values())
    hi = max(float(r.max()) for r in curves.values())
    if hi / lo < 100:  # all (nearly) equal, e.g. all exact: widen the axis so the curves are not at an edge
        for a in (ax, axr):
            a.set_xlim(lo / 10, hi * 10)
    ax.set_ylabel("fraction of requests ≤ x")
    ax.set_ylim(0, 1.02)
    ax.legend(fontsize=8, title="strategy", title_fontsize=8, loc="lower right")
    ax.set_title(f"Residual torque distribution · {len(c.requests)} requests")
    axr.set_yticks(np.arange(K), c.labels[::-1], fontsize=8)
    axr.set_ylim(-0.6, K - 0.4)
    axr.set_xlabel(f"residual torque norm (N·mm); values < {_FLOOR:g} drawn at {_FLOOR:g}")
    axr.set_title("each request (dots), quartiles and 5th–95th percentile (box) per strategy", fontsize=9)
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


def plot_attainable_set(c: Comparison, path: Path, gaze: Any = None) -> Path:
    """The attainable set at ``gaze`` (Fick mapping ``{"horizontal_deg", "vertical_deg"}`` or None =
    primary position) in 3-D and projected on the axis planes, with the requests at that gaze; below,
    every request's own margin (at its own gaze)."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    from scipy.spatial import ConvexHull

    g = normalise_gaze(gaze, "plot_gaze")
    if g is not None and "horizontal_deg" not in g:
        raise GazeError("plot_gaze", "must be Fick angles {horizontal_deg, vertical_deg} (requests carry Fick gazes)")
    hv = np.zeros(2) if g is None else np.array([g["horizontal_deg"], g["vertical_deg"]])
    S = attainable_set(c.model, None if not hv.any() else {"horizontal_deg": hv[0], "vertical_deg": hv[1]},
                       lower=c.lower, upper=c.upper)
    T = c.requests.torques
    here = np.all(np.abs(c.requests.gaze_array - hv) < 1e-9, axis=1)
    inside = c.attainable
    ins, out = here & inside, here & ~inside
    names = axis_names(c.model.eye)
    dense = int(here.sum()) > DENSE_POINTS  # too many requests for markers: a sample in 3-D, density in 2-D
    fig = Figure(figsize=(11, 11.5), layout="constrained")
    grid = fig.add_gridspec(3, 2, height_ratios=(1, 1, 0.8))
    ax3 = fig.add_subplot(grid[0, 0], projection="3d")
    if S.faces:
        poly = Poly3DCollection([S.vertices[f] for f in S.faces], alpha=0.18, facecolor="tab:blue",
                                edgecolor="tab:blue", linewidth=0.4)
        ax3.add_collection3d(poly)
    shown = np.flatnonzero(here)
    if dense:  # a fixed sample: the same picture on every run
        shown = np.sort(np.random.default_rng(0).choice(shown, DENSE_POINTS, replace=False))
    s_in, s_out = shown[inside[shown]], shown[~inside[shown]]
    ax3.scatter(*T[s_in].T, s=8 if not dense else 2, color="tab:green", depthshade=False)
    if s_out.size:
        ax3.scatter(*T[s_out].T, s=14 if not dense else 4, color="tab:red", marker="x", depthshade=False,
                    linewidths=1.0 if not dense else 0.5)
    lim = max(np.abs(S.vertices).max(), np.abs(T[here]).max() if here.any() else 0.0) * 1.05
    for setter in (ax3.set_xlim, ax3.set_ylim, ax3.set_zlim):
        setter(-lim, lim)
    ax3.set_xlabel(f"T{names[0]} (N·mm)", fontsize=8)
    ax3.set_ylabel(f"T{names[1]} (N·mm)", fontsize=8)
    ax3.set_zlabel(f"T{names[2]} (N·mm)", fontsize=8)
    ax3.set_title(f"volume {S.volume:.4g} (N·mm)³" + (f" · a sample of {DENSE_POINTS} of the {int(here.sum())} "
                                                       "requests at this gaze" if dense else ""), fontsize=9)
    share = 100.0 * out.sum() / max(1, here.sum())
    hexes = None
    for k, (a, b) in enumerate(((0, 2), (0, 1), (1, 2))):
        ax = fig.add_subplot(grid[(k + 1) // 2, (k + 1) % 2])
        P = S.vertices[:, [a, b]]
        if np.linalg.matrix_rank(P - P.mean(axis=0)) == 2:
            hull = ConvexHull(P)
            ring = P[np.append(hull.vertices, hull.vertices[0])]
            if dense:  # the outline over the density, so both stay visible
                ax.plot(*ring.T, color="tab:red", linewidth=1.4, zorder=3)
            else:
                ax.fill(*P[hull.vertices].T, color="tab:blue", alpha=0.18, label="attainable set (projection)")
        if dense:
            hexes = ax.hexbin(T[here, a], T[here, b], gridsize=45, bins="log", mincnt=1, cmap="viridis",
                              linewidths=0.0, zorder=2)
            ax.text(0.02, 0.98, f"outside: {share:.1f} % ({int(out.sum())} of {int(here.sum())})\n"
                                "red line: the set's projection",
                    transform=ax.transAxes, va="top", fontsize=8,
                    bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "0.7"}, zorder=4)
        else:
            ax.scatter(T[ins, a], T[ins, b], s=8, color="tab:green", label="inside")
            if out.any():
                ax.scatter(T[out, a], T[out, b], s=14, color="tab:red", marker="x", label="outside")
        ax.set_xlabel(f"T{names[a]} (N·mm)")
        ax.set_ylabel(f"T{names[b]} (N·mm)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
        if k == 0 and not dense:
            ax.legend(fontsize=8, loc="upper right")
    if hexes is not None:
        fig.colorbar(hexes, ax=fig.axes[1:4], shrink=0.6, label="requests per hexagon (log scale)")
    axm = fig.add_subplot(grid[2, :])
    m = c.margin
    n_out = int((~inside).sum())
    all_share = 100.0 * n_out / max(1, len(T))
    if len(T) <= DENSE_POINTS:
        idx = np.arange(len(T))
        axm.axhline(0.0, color="black", linewidth=0.8)
        axm.scatter(idx[inside], m[inside], s=10, color="tab:green", label="inside its own set (margin ≥ 0)")
        if (~inside).any():
            axm.scatter(idx[~inside], m[~inside], s=14, color="tab:red", marker="x", label="outside its own set")
        axm.set_xlabel("request (row order)")
        axm.set_ylabel("margin (N·mm)")
        axm.legend(fontsize=8, loc="lower right")
    else:  # a histogram of the margins: 10⁵ markers would be a carpet
        edges = np.histogram_bin_edges(m[np.isfinite(m)], bins=120)
        axm.hist(m[inside], bins=edges, color="tab:green", label="inside its own set (margin ≥ 0)")
        if n_out:
            axm.hist(m[~inside], bins=edges, color="tab:red", label=f"outside its own set: {all_share:.1f} %")
        axm.axvline(0.0, color="black", linewidth=0.8)
        axm.set_yscale("log")
        axm.set_xlabel("margin (N·mm)")
        axm.set_ylabel("requests")
        axm.legend(fontsize=8, loc="upper left")
    axm.grid(alpha=0.3)
    n_gazes = len(np.unique(c.requests.gaze_array, axis=0))
    axm.set_title("Each request's margin: signed distance to the boundary of the attainable set at the request's "
                  f"own gaze ({n_gazes} gaze{'s' if n_gazes != 1 else ''} in this run; outside: {n_out} of "
                  f"{len(T)}, {all_share:.1f} %)", fontsize=9)
    where = "primary position (h = 0°, v = 0°)" if not hv.any() else f"gaze h = {hv[0]:+g}°, v = {hv[1]:+g}°"
    drawn = f"{int(here.sum())} of {len(T)} requests are at this gaze and drawn in it"
    fig.suptitle(f"Attainable torque set at {where} · forces {S.lower.min():g}–{S.upper.max():g} N · "
                 f"{c.model.name} ({c.model.eye} eye)\n{drawn}: {int(ins.sum())} inside, {int(out.sum())} outside"
                 f" · all requests: {int(inside.sum())} inside, {int((~inside).sum())} outside")
    return _save(fig, path)


def write_plots(c: Comparison, out_dir: Path, *, gaze: Any = None,
                progress: Callable[[int, int, str], None] | None = None) -> list[Path]:
    """Every plot; ``gaze`` is where ``attainable_set.png`` draws the set (default primary position).
    ``progress(done, total, what)``: plots drawn of plots to draw, ``what`` the next file.
    Returns the paths written."""
    steps = [("tensions.png", lambda p: plot_tensions(c, p)), ("residuals.png", lambda p: plot_residuals(c, p)),
             ("active_count.png", lambda p: plot_active_counts(c, p)),
             ("attainable_set.png", lambda p: plot_attainable_set(c, p, gaze=gaze))]
    out = []
    for k, (name, draw) in enumerate(steps):
        if progress is not None:
            progress(k, len(steps), name)
        out.append(draw(out_dir / name))
    if progress is not None:
        progress(len(steps), len(steps), "done")
    return [p for p in out if p is not None]
