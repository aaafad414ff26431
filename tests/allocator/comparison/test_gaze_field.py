"""Fields of gaze (allocator.comparison.gaze_field, `eye-alloc map`): the same answers as the one-gaze
paths, the physics a map must show, and the files written."""

from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest
from PIL import Image

import allocator as al
from allocator import GazeError, OptionError
from allocator.cli import main
from allocator.comparison.gaze_field import gaze_field
from allocator.comparison.gaze_field_output import ANATOMICAL_LAYOUT, write_gaze_field

H = np.linspace(-30, 30, 7)
V = np.linspace(-24, 24, 5)


def test_the_hold_map_is_allocator_hold_at_every_gaze():
    f = gaze_field(horizontal_deg=H, vertical_deg=V)
    assert f.mode == "hold" and f.tensions.shape == (5, 7, 6) and f.status_counts() == {"optimal": 35}
    for j, v in enumerate(V):
        for i, h in enumerate(H):
            r = al.hold({"horizontal_deg": h, "vertical_deg": v}, physiology=False)
            np.testing.assert_allclose(f.torque[j, i], r.torque, rtol=1e-12, atol=1e-15)
            np.testing.assert_allclose(f.tensions[j, i], r.tensions, rtol=1e-7, atol=1e-10)
            assert f.active_count[j, i] == len(r.allocation.active)
    np.testing.assert_allclose(f.total_force, f.tensions.sum(axis=2))


@pytest.mark.parametrize("strategy", ["nonnegative_qp", "min_activation", "pseudo_inverse", "recruitment"])
def test_a_torque_map_is_allocate_at_every_gaze(strategy):
    f = gaze_field([0.0, 3.0, 12.0], strategy=strategy, eye="left", horizontal_deg=H[::2], vertical_deg=V[::2])
    for j, v in enumerate(V[::2]):
        for i, h in enumerate(H[::2]):
            r = al.allocate([0.0, 3.0, 12.0], strategy=strategy, eye="left", gaze={"horizontal_deg": h, "vertical_deg": v})
            np.testing.assert_allclose(f.tensions[j, i], r.tensions, rtol=1e-6, atol=1e-9)
            assert f.status[j, i] == r.status


def test_unattainable_gazes_are_outside_the_attainable_set():
    f = gaze_field([0.0, 0.0, -10.0], horizontal_deg=np.linspace(-40, 40, 21), vertical_deg=np.linspace(-40, 40, 21))  # abduction
    out = f.status == "unattainable"
    assert out.any() and (~out).any()
    assert np.all(f.margin[out] < 0) and np.all(f.margin[~out] >= -1e-9)
    assert np.all(f.residual_norm[out] > 0)


def test_each_muscle_pulls_hardest_in_its_field_of_action():
    f = gaze_field(horizontal_deg=np.linspace(-40, 40, 21), vertical_deg=np.linspace(-40, 40, 21))
    at = {m: np.unravel_index(np.argmax(f.tensions[..., i]), f.shape) for i, m in enumerate(f.muscles)}
    h = {m: f.horizontal_deg[k[1]] for m, k in at.items()}
    v = {m: f.vertical_deg[k[0]] for m, k in at.items()}
    assert h["LR"] < 0 < h["MR"]                       # abduction / adduction (+ adduction)
    assert v["SR"] > 0 and v["IO"] > 0 and v["IR"] < 0 and v["SO"] < 0
    # The layout's columns follow the fields: temporal (abducting side) left, nasal right.
    assert [row[0] for row in ANATOMICAL_LAYOUT] == ["SR", "LR", "IR"]
    assert [row[1] for row in ANATOMICAL_LAYOUT] == ["IO", "MR", "SO"]


def test_the_left_eye_map_mirrors_the_right_in_anatomical_gaze():
    right = gaze_field(horizontal_deg=H, vertical_deg=V, eye="right")
    left = gaze_field(horizontal_deg=H, vertical_deg=V, eye="left")
    np.testing.assert_allclose(left.tensions, right.tensions, rtol=1e-7, atol=1e-10)


def test_bad_grids_and_options_are_typed_errors():
    with pytest.raises(GazeError, match="horizontal_deg"):
        gaze_field(horizontal_deg=[0, 60])
    with pytest.raises(GazeError, match="increase"):
        gaze_field(vertical_deg=[10, 0])
    with pytest.raises(OptionError, match="tissue"):
        gaze_field(tissue=False)
    with pytest.raises(OptionError, match="torque"):
        gaze_field([1.0, 2.0])


def test_written_files_hold_the_numbers_and_titled_maps(tmp_path):
    f = gaze_field([0.0, 0.0, 10.0], horizontal_deg=H, vertical_deg=V)
    paths = write_gaze_field(f, tmp_path)
    names = sorted(p.name for p in paths)
    assert names == sorted(["gaze_field.parquet", "gaze_field.csv", "manifest.json"]
                           + [f"map_{q}.png" for q in ("tension", "total_force", "active_count", "margin", "status")])
    t = pq.read_table(tmp_path / "gaze_field.parquet").to_pydict()
    assert len(t["status"]) == 35
    np.testing.assert_array_equal(np.reshape(t["tension_MR"], (5, 7)), f.tensions[..., 1])
    m = json.loads((tmp_path / "manifest.json").read_text())
    assert m["columns"]["tension_LR"] == "N" and m["columns"]["margin"] == "N·mm" and m["torque_N_mm"] == [0, 0, 10]
    title = Image.open(tmp_path / "map_tension.png").text["Title"]
    assert "Tension per muscle" in title and "temporal | nasal" in title and "torque [0, 0, 10] N·mm" in title


def test_cli_map_defaults_to_a_41_by_41_hold_map(tmp_path, capsys):
    assert main(["map", "--out", str(tmp_path / "m"), "--quantity", "status"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["gazes"] == 41 * 41 and out["statuses"] == {"optimal": 1681}
    assert sorted(out["files"]) == ["gaze_field.csv", "gaze_field.parquet", "manifest.json", "map_status.png"]


def test_cli_map_bad_grid_is_one_line_and_status_2(tmp_path, capsys):
    assert main(["map", "--out", str(tmp_path / "m"), "--horizontal", "-10", "10", "2.5"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("eye-alloc: error: --horizontal") and len(err.splitlines()) == 1
