"""``eye-alloc reproduce``, ``simulate`` and ``hold`` end to end (short settings)."""

import json
import re

import numpy as np
import pyarrow.parquet as pq
import pytest

from allocator.cli import main
from allocator.reproduction.claims import VERDICTS
from allocator.dynamics.trajectories import MOTIONS


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro")
    assert main(["reproduce", "--out", str(out), "--quick"]) == 0
    return out


def test_reproduce_writes_claims_report_and_figures(report_dir, capsys):
    claims = json.loads((report_dir / "reproduction.json").read_text())
    assert isinstance(claims, list) and len(claims) >= 20
    for c in claims:
        assert set(c) == {"id", "claim", "paper", "ours", "verdict"}
        assert c["verdict"] in VERDICTS
        assert all(isinstance(c[k], str) and c[k] for k in c)
    ids = [c["id"] for c in claims]
    assert len(ids) == len(set(ids))
    for motion in MOTIONS:
        t4 = [c for c in claims if "Table 4" in c["claim"] and motion.capitalize() in c["claim"]]
        assert len(t4) == 1, motion
    report = (report_dir / "report.md").read_text()
    figures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report)
    assert len(figures) >= 7
    for f in figures:
        data = (report_dir / f).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n", f
    assert "| id | claim | paper says | we find | verdict |" in report
    details = json.loads((report_dir / "details.json").read_text())
    assert set(details["motions"]) == set(MOTIONS)


def test_reproduce_verdicts_follow_the_numbers(report_dir):
    claims = {c["id"]: c for c in json.loads((report_dir / "reproduction.json").read_text())}
    details = json.loads((report_dir / "details.json").read_text())
    for motion in MOTIONS:
        status = details["motions"][motion]["table4"]["status"]
        assert (claims[f"table4-{motion}"]["verdict"] == "reproduced") == (status == "optimal")
    two = details["simulations"]["depression_two"]
    assert (claims["depression-two-muscle-drift"]["verdict"] == "partly") == (two["final_off_axis_deg"][2] < 0)
    assert claims["adduction-tz"]["verdict"] == "not_testable"


def test_simulate_end_to_end(tmp_path, capsys):
    out = tmp_path / "add.parquet"
    rc = main(["simulate", "--motion", "adduction", "--dt", "0.01", "--strategy", "pseudo_inverse",
               "-o", "group=adduction", "--out", str(out)])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["final_on_axis_deg"] == pytest.approx(10.0, abs=1e-9)
    t = pq.read_table(out)
    assert t.num_rows == 11
    assert (tmp_path / "add.png").read_bytes()[:4] == b"\x89PNG"
    assert np.nanmax(np.abs(t.column("residual_z_n_mm").to_numpy())) < 1e-12

    prof = tmp_path / "gaze.csv"
    prof.write_text("t_s,horizontal_deg,vertical_deg\n0,0,0\n0.05,-8,4\n0.1,-15,0\n")
    csv_out = tmp_path / "g.csv"
    # The default (shape-preserving, at rest at both ends) profile has larger accelerations than the
    # old rotation spline, so the held-acceleration integration needs a finer step for the same
    # tracking bound: error 0.30° at dt = 10 ms, 0.012° at 2 ms (second order in dt).
    rc = main(["simulate", "--profile", str(prof), "--dt", "0.002", "--physiology", "on", "--tissue", "upat",
               "--out", str(csv_out), "--no-plot"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["physiology"]["family"] == "thelen2003"
    assert summary["final_tracking_error_deg"] < 0.05
    assert csv_out.exists() and not (tmp_path / "g.png").exists()


def test_hold_cli(capsys):
    assert main(["hold", "--gaze", "15", "-5", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["status"] == "optimal"
    assert d["physiology"]["family"] == "thelen2003" and d["tissue"]["elastic_n_mm_per_rad"] == 2.225
    assert set(d["tensions"]) == {"LR", "MR", "SR", "IR", "SO", "IO"}


def test_cli_errors_are_typed(capsys):
    assert main(["hold", "--gaze", "15", "0", "--tissue", "{\"k\": 1}"]) == 2
    err = capsys.readouterr().err
    assert "tissue.k" in err and "elastic_n_mm_per_rad" in err
    assert main(["simulate", "--motion", "adduction", "--dt", "0.03", "--out", "x.csv"]) == 2
    assert "dt_s" in capsys.readouterr().err
