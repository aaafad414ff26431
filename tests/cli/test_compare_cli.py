"""`eye-alloc compare`: suites and input files, the printed table, --quiet, malformed input writes
nothing, and a run on a Dask scheduler over tcp writes the numbers of the in-process run."""

import json

import numpy as np
import pyarrow.parquet as pq
import pytest

from allocator.cli import main
from allocator.comparison.table import TIMING_COLUMNS


def run(*argv):
    return main(["compare", *map(str, argv)])


def test_primitives_suite_prints_table_and_writes_files(tmp_path, capsys):
    out = tmp_path / "prim"
    code = run("--suite", "primitives", "--strategies", "pseudo_inverse", "nonnegative_qp",
               "pseudo_inverse:muscles_off=SR,LR,MR,IO", "--timing-repeats", 1, "--out", out)
    assert code == 0
    text = capsys.readouterr().out
    for word in ("6 requests", "nonnegative_qp", "muscles_off", "resid.", "wrote 9 files"):
        assert word in text
    rows = pq.read_table(out / "results.parquet").to_pydict()
    assert len(rows["request"]) == 18
    two = [i for i, s in enumerate(rows["strategy"]) if s == "pseudo_inverse:muscles_off=SR,LR,MR,IO"]
    # The paper's two-muscle depression group (SO, IR only) cannot produce the primitive torques exactly.
    assert min(rows["residual_norm"][i] for i in two) > 1e-3
    m = json.loads((out / "manifest.json").read_text())
    assert m["cli_arguments"]["suite"] == "primitives" and m["cli_arguments"]["timing_repeats"] == 1


@pytest.mark.parametrize("fmt", ["csv", "jsonl", "parquet"])
def test_input_files(tmp_path, capsys, fmt):
    import pyarrow as pa

    recs = [{"torque_x": 1.0, "torque_y": 0.5, "torque_z": -2.0, "gaze_horizontal_deg": 10.0, "gaze_vertical_deg": 5.0},
            {"torque_x": 40.0, "torque_y": 0.0, "torque_z": 0.0, "gaze_horizontal_deg": 0.0, "gaze_vertical_deg": 0.0}]
    path = tmp_path / f"req.{fmt}"
    if fmt == "csv":
        path.write_text(",".join(recs[0]) + "\n" + "\n".join(",".join(str(v) for v in r.values()) for r in recs) + "\n")
    elif fmt == "jsonl":
        path.write_text("\n".join(json.dumps(r) for r in recs))
    else:
        pq.write_table(pa.Table.from_pylist(recs), path)
    out = tmp_path / "o"
    assert run("--input", path, "--strategies", "nonnegative_qp", "--no-plots", "--quiet", "--out", out) == 0
    assert capsys.readouterr().out == ""
    rows = pq.read_table(out / "results.parquet").to_pydict()
    assert rows["gaze_horizontal_deg"] == [10.0, 0.0]
    assert rows["status"] == ["optimal", "unattainable"] and rows["attainable"] == [True, False]
    m = json.loads((out / "manifest.json").read_text())
    assert m["requests"]["format"] == fmt and len(m["requests"]["sha256"]) == 64
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "results.csv", "results.parquet",
                                                     "summary.csv", "summary.md"]


def test_gaze_grid_and_random_suites(tmp_path):
    assert run("--suite", "gaze-grid", "--grid-limit", 10, "--grid-step", 10, "--strategies", "min_activation",
               "--no-plots", "-q", "--out", tmp_path / "g") == 0
    g = pq.read_table(tmp_path / "g" / "results.parquet").to_pydict()
    assert len(g["request"]) == 9 and set(g["gaze_vertical_deg"]) == {-10.0, 0.0, 10.0}
    assert run("--suite", "random", "--n", 40, "--seed", 3, "--outside-fraction", 0.25, "--strategies",
               "nonnegative_qp", "--no-plots", "-q", "--out", tmp_path / "r") == 0
    r = pq.read_table(tmp_path / "r" / "results.parquet").to_pydict()
    assert r["attainable"].count(False) == 10 and r["label"].count("outside") == 10
    m = json.loads((tmp_path / "r" / "manifest.json").read_text())
    assert m["requests"]["params"]["seed"] == 3


def test_malformed_input_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("torque_x,torque_y,torque_z\n1,2,3\n4,five,6\n")
    out = tmp_path / "never"
    assert run("--input", bad, "--out", out) == 2
    err = capsys.readouterr().err
    assert "bad.csv: row 2 (line 3), column torque_y: 'five' is not a number" in err
    assert not out.exists()
    assert run("--suite", "primitives", "--strategies", "nonnegative_qp", "quickest", "--out", out) == 2
    err = capsys.readouterr().err
    assert "strategies[1]" in err and "valid choices" in err and not out.exists()
    assert run("--suite", "primitives", "--dask", "cluster9", "--out", out) == 2
    assert "tcp://HOST:PORT" in capsys.readouterr().err and not out.exists()


def test_dask_over_tcp_equals_in_process(tmp_path):
    from distributed import LocalCluster

    args = ["--suite", "random", "--n", 60, "--seed", 8, "--strategies", "pseudo_inverse", "nonnegative_qp",
            "min_activation", "--partitions", 3, "--timing-repeats", 1, "--no-plots", "-q"]
    assert run(*args, "--out", tmp_path / "local") == 0
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, protocol="tcp", host="127.0.0.1",
                      dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        assert run(*args, "--dask", cluster.scheduler_address, "--out", tmp_path / "dask") == 0
    a = pq.read_table(tmp_path / "local" / "results.parquet")
    b = pq.read_table(tmp_path / "dask" / "results.parquet")
    assert a.schema == b.schema
    for name in a.column_names:
        if name not in TIMING_COLUMNS:
            assert a.column(name).to_pylist() == b.column(name).to_pylist(), name
    ma = json.loads((tmp_path / "local" / "manifest.json").read_text())
    mb = json.loads((tmp_path / "dask" / "manifest.json").read_text())
    assert ma["execution"]["engine"] == "in-process"
    assert mb["execution"]["engine"] == "dask" and mb["execution"]["workers"] == 2 and mb["execution"]["partitions"] == 3
    sa = np.genfromtxt(tmp_path / "local" / "summary.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
    sb = np.genfromtxt(tmp_path / "dask" / "summary.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
    for name in sa.dtype.names:
        if name not in TIMING_COLUMNS:
            assert list(sa[name]) == list(sb[name]), name
