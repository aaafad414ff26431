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
