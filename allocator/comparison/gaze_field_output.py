"""Fields of gaze out: heat maps (PNG, matplotlib Agg canvas), the numbers (Parquet, CSV) and a manifest.

* ``map_tension.png`` — one heat map per muscle in **anatomical layout**: for the six human muscles a
  3 × 2 grid with the temporal muscles (SR, LR, IR) in the left column and the nasal ones (IO, MR, SO)
  in the right, elevators on top — the arrangement of their fields of action, consistent with the maps'
  horizontal axis, which runs towards adduction (nasal) to the right for either eye. One colour scale
  (N) for all muscles, so the maps compare; the black line is the boundary of the attainable set
  (margin 0), where one is in the grid.
* ``map_total_force.png`` (N), ``map_active_count.png``, ``map_margin.png`` (N·mm, diverging about 0),
  ``map_status.png`` (one colour per status) — one map each.

Every map is drawn with ``pcolormesh`` on the grid's own cell edges, horizontal gaze (deg, + adduction)
across and vertical gaze (deg, + elevation) up, with units and a colour bar.
"""

from __future__ import annotations

import json
import platform
from pathlib import Path
from typing import Any

import numpy as np

from .._result import STATUSES
from .gaze_field import QUANTITIES, GazeField

__all__ = ["plot_gaze_field", "write_gaze_field", "ANATOMICAL_LAYOUT"]

#: Rows × columns of the six human muscles' panels: temporal column left, nasal right, elevators on top.
ANATOMICAL_LAYOUT = (("SR", "IO"), ("LR", "MR"), ("IR", "SO"))
_DPI = 110
_LABELS = {"total_force": ("total force Σ tensions", "N"), "active_count": ("active muscles", "count"),
           "margin": ("attainability margin", "N·mm"), "status": ("status", "")}
_STATUS_COLOURS = {"optimal": "#4daf4a", "unattainable": "#e41a1c", "negative_tension": "#984ea3",
                   "above_maximum": "#ff7f00", "solver_error": "#000000"}


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges around grid centres (half-way between neighbours; ±0.5° around a single centre)."""
    if centres.size == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    mid = 0.5 * (centres[1:] + centres[:-1])
    return np.concatenate([[2 * centres[0] - mid[0]], mid, [2 * centres[-1] - mid[-1]]])


def _layout(muscles: tuple[str, ...]) -> list[list[str | None]]:
    if set(muscles) == {m for row in ANATOMICAL_LAYOUT for m in row}:
        return [list(row) for row in ANATOMICAL_LAYOUT]
    cols = 3
    rows = [list(muscles[i:i + cols]) for i in range(0, len(muscles), cols)]
    rows[-1] += [None] * (cols - len(rows[-1]))
    return rows


def _axes_labels(ax: Any, f: GazeField, *, left: bool, bottom: bool) -> None:
    if bottom:
        ax.set_xlabel("horizontal gaze (°, + adduction)")
    if left:
        ax.set_ylabel("vertical gaze (°, + elevation)")
    ax.set_aspect("equal")


def _boundary(ax: Any, f: GazeField) -> None:
    if f.margin.shape[0] > 1 and f.margin.shape[1] > 1 and f.margin.min() < 0 < f.margin.max():
        ax.contour(f.horizontal_deg, f.vertical_deg, f.margin, levels=[0.0], colors="black", linewidths=1.0)


def _title(f: GazeField, what: str) -> str:
    load = ("hold torque kφ against the tissue's elastic torque" if f.mode == "hold"
            else f"torque [{', '.join(f'{x:g}' for x in f.torque[0, 0])}] N·mm")
    return f"{what}\n{load}\n{f.strategy} · {f.model} ({f.eye} eye) · {f.shape[0]}×{f.shape[1]} gazes"


def _save(fig: Any, path: Path) -> Path:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=_DPI, metadata={"Title": fig._suptitle.get_text() if fig._suptitle else "",
                                          "Software": "eye-muscle-allocator (matplotlib Agg)"})
    return path


def plot_gaze_field(f: GazeField, path: str | Path, quantity: str = "tension") -> Path:
    """Draw ``quantity`` (one of :data:`~allocator.comparison.gaze_field.QUANTITIES`) of the field to ``path``."""
    from matplotlib import colormaps  # matplotlib where it draws: 1 s of import a CLI allocation never pays
    from matplotlib.colors import BoundaryNorm, ListedColormap, Normalize, TwoSlopeNorm
    from matplotlib.figure import Figure

    if quantity not in QUANTITIES:
        from .._errors import OptionError

        raise OptionError("quantity", f"unknown quantity {quantity!r}", choices=QUANTITIES)
    p = Path(path)
    xe, ye = _edges(f.horizontal_deg), _edges(f.vertical_deg)
    if quantity == "tension":
        rows = _layout(f.muscles)
        fig = Figure(figsize=(3.3 * len(rows[0]) + 1.2, 3.0 * len(rows) + 0.9), layout="constrained")
        axes = fig.subplots(len(rows), len(rows[0]), squeeze=False, sharex=True, sharey=True)
        top = float(np.nanmax(f.tensions)) if np.isfinite(f.tensions).any() else 1.0
        low = min(0.0, float(np.nanmin(f.tensions)))  # negative tensions (pseudo_inverse) drawn, not clipped
        norm = Normalize(vmin=low, vmax=max(top, low + 1e-12))
        mesh = None
        for r, row in enumerate(rows):
            for c, name in enumerate(row):
                ax = axes[r][c]
                if name is None:
                    ax.set_visible(False)
                    continue
                i = f.muscles.index(name)
                mesh = ax.pcolormesh(xe, ye, f.tensions[..., i], cmap="viridis", norm=norm, shading="flat")
                _boundary(ax, f)
                ax.set_title(f"{name}  (max {np.nanmax(f.tensions[..., i]):.3g} N)", fontsize=10)
                _axes_labels(ax, f, left=c == 0, bottom=r == len(rows) - 1)
        fig.colorbar(mesh, ax=axes, label="tension λF (N)", shrink=0.9)
        side = "temporal | nasal columns" if rows == [list(x) for x in ANATOMICAL_LAYOUT] else "model order"
        fig.suptitle(_title(f, f"Tension per muscle ({side}; black line: edge of the attainable set)"), fontsize=9)
        return _save(fig, p)
    fig = Figure(figsize=(7.2, 6.0), layout="constrained")
    ax = fig.add_subplot()
    label, unit = _LABELS[quantity]
    if quantity == "status":
        present = [s for s in STATUSES if (f.status == s).any()] or ["optimal"]
        codes = np.vectorize(lambda s: present.index(s) if s in present else -1)(f.status).astype(float)
        cmap = ListedColormap([_STATUS_COLOURS.get(s, "#999999") for s in present])
        norm = BoundaryNorm(np.arange(len(present) + 1) - 0.5, len(present))
        mesh = ax.pcolormesh(xe, ye, codes, cmap=cmap, norm=norm, shading="flat")
        bar = fig.colorbar(mesh, ax=ax, ticks=range(len(present)))
        bar.ax.set_yticklabels([f"{s} ({int((f.status == s).sum())})" for s in present])
    elif quantity == "margin":
        lim = float(np.nanmax(np.abs(f.margin))) or 1.0
        norm = TwoSlopeNorm(vcenter=0.0, vmin=min(-1e-12, float(f.margin.min())), vmax=max(1e-12, float(f.margin.max())))
        mesh = ax.pcolormesh(xe, ye, f.margin, cmap=colormaps["RdBu"], norm=norm, shading="flat")
        fig.colorbar(mesh, ax=ax, label=f"{label} ({unit}; > 0 inside, |max| {lim:.3g})")
    elif quantity == "active_count":
        n = len(f.muscles)
        cmap = colormaps["viridis"].resampled(n + 1)
        mesh = ax.pcolormesh(xe, ye, f.active_count, cmap=cmap, norm=BoundaryNorm(np.arange(n + 2) - 0.5, n + 1),
                             shading="flat")
        fig.colorbar(mesh, ax=ax, label=label, ticks=range(n + 1))
    else:
        mesh = ax.pcolormesh(xe, ye, getattr(f, quantity), cmap="viridis", shading="flat")
        fig.colorbar(mesh, ax=ax, label=f"{label} ({unit})")
    if quantity != "margin":
        _boundary(ax, f)
    _axes_labels(ax, f, left=True, bottom=True)
    fig.suptitle(_title(f, label.capitalize()), fontsize=9)
    return _save(fig, p)


def write_gaze_field(f: GazeField, out_dir: str | Path, *, quantities: tuple[str, ...] = QUANTITIES,
                     plots: bool = True, manifest_extra: dict[str, Any] | None = None) -> list[Path]:
    """Write ``gaze_field.parquet``, ``gaze_field.csv`` (one row per gaze; units in the manifest), a
    ``map_<quantity>.png`` per quantity and ``manifest.json`` into ``out_dir``. Returns the paths."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from .. import __version__
    from .io import _write_csv

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cols = f.columns()
    written = []
    pq.write_table(pa.table(cols), out / "gaze_field.parquet")
    written.append(out / "gaze_field.parquet")
    _write_csv(out / "gaze_field.csv", cols, list(cols))
    written.append(out / "gaze_field.csv")
    if plots:
        written += [plot_gaze_field(f, out / f"map_{q}.png", q) for q in quantities]
    manifest = {
        "schema": "eye-muscle-allocator/gaze-field-manifest/1",
        "version": __version__,
        "python": platform.python_version(),
        "mode": f.mode,
        "torque_N_mm": None if f.mode == "hold" else f.torque[0, 0].tolist(),
        "tissue": f.tissue,
        "strategy": f.strategy,
        "options": f.options,
        "model": f.model,
        "eye": f.eye,
        "horizontal_deg": f.horizontal_deg.tolist(),
        "vertical_deg": f.vertical_deg.tolist(),
        "statuses": f.status_counts(),
        "columns": f.column_units(),
        "files": [p.name for p in written] + ["manifest.json"],
        **(manifest_extra or {}),
    }
    (out / "manifest.json").write_text(json.dumps(manifest, indent=2), encoding="utf-8")
    written.append(out / "manifest.json")
    return written
