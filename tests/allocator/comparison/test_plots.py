"""Comparison plots for real runs: what each PNG draws (its Title text chunk) and that it is drawn."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from allocator import GazeError, compare
from allocator.comparison.plots import (
    MAX_TENSION_PANELS,
    axis_names,
    plot_attainable_set,
    plot_residuals,
    plot_tensions,
)
from allocator.comparison.suites import gaze_grid_requests as gaze_grid_suite
from allocator.comparison.suites import random_requests as random_suite


def _png(path):
    with Image.open(path) as im:
        im.load()
        return im.text.get("Title", ""), np.asarray(im.convert("RGB"))


@pytest.fixture(scope="module")
def grid():
    # Several gazes, two strategies that coincide (two backends of one QP) and one that differs.
    req = gaze_grid_suite(limit_deg=20.0, step_deg=10.0)
    return compare(req, ["nonnegative_qp", "nonnegative_qp:backend=osqp", "pseudo_inverse"], timing_repeats=1)


def test_attainable_set_default_is_primary_position_with_all_margins(grid, tmp_path):
    title, px = _png(plot_attainable_set(grid, tmp_path / "a.png"))
    n = len(grid.requests)
    at_primary = int(np.all(grid.requests.gaze_array == 0, axis=1).sum())
    assert "primary position" in title
    assert f"{at_primary} of {n} requests are at this gaze" in title
    assert px.std() > 10


def test_attainable_set_at_a_chosen_gaze(grid, tmp_path):
    title, _ = _png(plot_attainable_set(grid, tmp_path / "b.png", gaze={"horizontal_deg": 10.0, "vertical_deg": -10.0}))
    here = int(np.all(np.abs(grid.requests.gaze_array - [10.0, -10.0]) < 1e-9, axis=1).sum())
    assert here >= 1 and "gaze h = +10°, v = -10°" in title and f"{here} of {len(grid.requests)}" in title
    with pytest.raises(GazeError):
        plot_attainable_set(grid, tmp_path / "c.png", gaze={"horizontal_deg": 70.0, "vertical_deg": 0.0})


def test_tensions_for_many_requests_are_distributions(tmp_path):
    c = compare(random_suite(n=MAX_TENSION_PANELS * 5, seed=3), ["pseudo_inverse", "nonnegative_qp"],
                timing_repeats=1)
    path = plot_tensions(c, tmp_path / "t.png")
    assert path is not None
    title, px = _png(path)
    assert f"Tension distribution per muscle over {MAX_TENSION_PANELS * 5} requests" in title
    assert px.std() > 10


def test_tensions_for_few_requests_are_bars(tmp_path):
    c = compare(random_suite(n=4, seed=3), ["nonnegative_qp"], timing_repeats=1)
    title, _ = _png(plot_tensions(c, tmp_path / "t.png"))
    assert title.startswith("Muscle tensions per strategy")


def test_residuals_keep_coinciding_strategies_visible(grid, tmp_path):
    path = plot_residuals(grid, tmp_path / "r.png")
    _, px = _png(path)
    # Every strategy's colour (tab10 0, 1, 2) appears in the picture, although 0 and 1 coincide.
    from matplotlib import colormaps

    for k in range(3):
        rgb = (np.array(colormaps["tab10"](k)[:3]) * 255).round()
        near = np.abs(px.astype(float) - rgb).max(axis=2) < 12
        assert near.sum() > 100, f"strategy {grid.labels[k]} is not visible"


def test_axis_names_are_anatomical():
    assert axis_names("right") == ("x elevation", "y extorsion", "z adduction")
    assert axis_names("left") == ("x elevation", "y intorsion", "z abduction")


def _drawn(monkeypatch, module):
    """The figures a plot function draws (its save function captured, the PNG still written)."""
    figs = []
    real = module._save if hasattr(module, "_save") else module.save_png

    def keep(fig, path, *a, **kw):
        figs.append(fig)
        return real(fig, path, *a, **kw)

    monkeypatch.setattr(module, "_save" if hasattr(module, "_save") else "save_png", keep)
    return figs


def _legends_clear_of_axes(fig):
    """No legend box overlaps the area of an axes that shows data (a legend outside its axes)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)  # pyplot's close leaves a figure without a drawing canvas
    canvas.draw()
    r = canvas.get_renderer()
    boxes = [lg.get_window_extent(r) for lg in [*fig.legends, *(a.get_legend() for a in fig.axes if a.get_legend())]]
    return all(not b.overlaps(a.get_window_extent(r)) for b in boxes for a in fig.axes if a.get_visible())


def test_tension_panels_name_their_gaze_and_legends_stay_off_the_data(monkeypatch, tmp_path):
    import allocator.comparison.plots as plots

    figs = _drawn(monkeypatch, plots)
    small = compare(gaze_grid_suite(limit_deg=10.0, step_deg=10.0), ["nonnegative_qp", "pseudo_inverse"])
    plot_tensions(small, tmp_path / "t9.png")
    titles = [a.get_title() for a in figs[-1].axes if a.get_visible()]
    for (h, v), title in zip(small.requests.gaze_array, titles):
        assert f"gaze h = {h:+g}°, v = {v:+g}°" in title
    assert _legends_clear_of_axes(figs[-1])
    big = compare(gaze_grid_suite(limit_deg=20.0, step_deg=10.0), ["nonnegative_qp", "pseudo_inverse"])
    plot_tensions(big, tmp_path / "t25.png")
    assert "over 25 requests at 25 gazes" in figs[-1]._suptitle.get_text()
    assert _legends_clear_of_axes(figs[-1])


def test_many_requests_draw_density_with_the_outside_share(monkeypatch, tmp_path):
    import allocator.comparison.plots as plots

    figs = _drawn(monkeypatch, plots)
    n = plots.DENSE_POINTS + 500
    c = compare(random_suite(n=n, seed=4, outside_fraction=0.2), ["pseudo_inverse"])
    title, px = _png(plot_attainable_set(c, tmp_path / "dense.png"))
    n_out = int((~c.attainable).sum())
    assert f"{n} of {n} requests are at this gaze" in title and px.std() > 10
    fig = figs[-1]
    texts = [t.get_text() for a in fig.axes for t in a.texts]
    share = f"outside: {100 * n_out / n:.1f} % ({n_out} of {n})"
    assert sum(share in t for t in texts) == 3  # one per projection
    from matplotlib.collections import PolyCollection

    assert sum(isinstance(col, PolyCollection) for a in fig.axes for col in a.collections) >= 3  # hexbins
    assert f"a sample of {plots.DENSE_POINTS} of the {n} requests" in fig.axes[0].get_title()
    assert any(f"outside: {n_out} of {n}, " in a.get_title() for a in fig.axes)  # the margins' panel


def test_simulation_legends_stay_off_the_data(monkeypatch, tmp_path):
    import allocator.dynamics.plots as dplots
    from allocator.dynamics import primitive_motion, simulate

    figs = _drawn(monkeypatch, dplots)
    r = simulate(primitive_motion("depression", dt_s=2e-3), strategy="pseudo_inverse",
                 muscles_off=["LR", "MR", "SR", "IO"])
    dplots.plot_simulation(r, tmp_path / "dep.png")
    fig = figs[-1]
    assert len(fig.legends) == 1 and "sum of the muscles' torques" in [t.get_text() for t in fig.legends[0].texts]
    assert _legends_clear_of_axes(fig)
