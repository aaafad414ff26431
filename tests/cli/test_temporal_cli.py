"""``eye-alloc compare --temporal``: request files with a time_s column and .mot motions allocated as a
time series; sequence.csv holds the library's causal answer; bad specs are one-line errors."""

from __future__ import annotations

import csv
import json

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from allocator.cli import main
from allocator.temporal import allocate_sequence

from ..allocator.temporal.sequences import saccade

SPEC = "smoothing=4,rate_limit_N_per_s=20,rate_limit_N_per_s.MR=10,activation_ms=upat"
SETTINGS = dict(smoothing=4.0, rate_limit_N_per_s={"LR": 20.0, "MR": 10.0, "SR": 20.0, "IR": 20.0, "SO": 20.0,
                                                   "IO": 20.0}, activation_ms="upat")


def _read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize("fmt", ["csv", "jsonl", "parquet"])
def test_a_request_file_with_times_is_a_sequence(tmp_path, fmt):
    T, gz, t = saccade(31, N=60)
    recs = [{"time_s": float(t[k]), "torque_x": float(T[k, 0]), "torque_y": float(T[k, 1]), "torque_z": float(T[k, 2]),
             "gaze_horizontal_deg": float(gz[k, 0]), "gaze_vertical_deg": float(gz[k, 1])} for k in range(len(t))]
    path = tmp_path / f"track.{fmt}"
    if fmt == "csv":
        path.write_text(",".join(recs[0]) + "\n" + "\n".join(",".join(repr(v) for v in r.values()) for r in recs) + "\n")
    elif fmt == "jsonl":
        path.write_text("\n".join(json.dumps(r) for r in recs))
    else:
        pq.write_table(pa.Table.from_pylist(recs), path)
    out = tmp_path / "o"
    assert main(["compare", "--input", str(path), "--strategies", "nonnegative_qp", "--temporal", SPEC,
                 "--timing-repeats", "1", "-q", "--out", str(out)]) == 0
    rows = _read(out / "sequence.csv")
    lib = allocate_sequence(T, gazes=gz, times_s=t, **SETTINGS)
    F = np.array([[float(r[f"{m}_N"]) for m in lib.muscles] for r in rows])
    np.testing.assert_array_equal(F, lib.forces)
    assert [r["status"] for r in rows] == lib.status.tolist()
    assert [float(r["time_s"]) for r in rows] == t.tolist()
    labels = [[r[f"{m}_limit"] for m in lib.muscles] for r in rows]
    assert labels == lib.limits.tolist() and any("rate" in row for row in labels)
    assert (out / "force-histories.png").stat().st_size > 1000


def test_a_motion_file_gives_the_times(tmp_path):
    from allocator.opensim import motion_requests, read_motion, write_storage

    t = np.arange(40) * 1e-3
    jerk = 10 * (t / t[-1]) ** 3 - 15 * (t / t[-1]) ** 4 + 6 * (t / t[-1]) ** 5
    write_storage(tmp_path / "in.mot", t, {"r_eye_add_abd": 8 * jerk, "r_eye_sup_inf": 0 * t, "r_eye_inc_exc": 0 * t},
                  in_degrees=True)
    out = tmp_path / "o"
    assert main(["compare", "--motion-file", str(tmp_path / "in.mot"), "--model", "upat", "--strategies",
                 "nonnegative_qp", "--temporal", "smoothing=2,rate_limit_N_per_s=5", "--no-plots", "-q",
                 "--timing-repeats", "1", "--out", str(out)]) == 0
    rows = _read(out / "sequence.csv")
    from allocator.cli._common import load_model

    model = load_model("upat", None)
    rs = motion_requests(read_motion(tmp_path / "in.mot", model), model)
    lib = allocate_sequence(rs.torques, gazes=rs.gazes, times_s=t, model=model, smoothing=2.0, rate_limit_N_per_s=5.0)
    np.testing.assert_array_equal(np.array([[float(r[f"{m}_N"]) for m in lib.muscles] for r in rows]), lib.forces)
    assert not (out / "force-histories.png").exists()


@pytest.mark.parametrize("spec,words", [
    ("smoothing=4,bogus=1", "unknown key 'bogus'"),
    ("smoothing", "key=value"),
    ("rate_limit_N_per_s=10", "dt_s=… in --temporal"),
    ("smoothing=-1", "smoothing"),
    ("rate_limit_N_per_s.XX=1,dt_s=0.001", "XX"),
])
def test_bad_temporal_specs_are_one_line_errors(tmp_path, capsys, spec, words):
    out = tmp_path / "o"
    assert main(["compare", "--suite", "primitives", "--strategies", "nonnegative_qp", "--temporal", spec, "-q",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and words in err and "--temporal" in err, err
    assert not out.exists()
