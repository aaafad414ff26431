"""`eye-alloc strategies`, quiet broken pipes, strict JSON from `simulate`, `python -m allocator.cli`."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import allocator
from allocator.cli import main
from allocator.cli._json import dumps

ROOT = Path(__file__).resolve().parents[2]


def _cli(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "allocator.cli", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=300, **kw)


def test_strategies_json_is_the_library_registry(capsys):
    assert main(["strategies", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["strategies"] == json.loads(json.dumps(allocator.strategies()))
    assert d["backends"] == list(allocator.backends())


def test_strategies_table_lists_every_option_with_type_default_and_unit(capsys):
    assert main(["strategies"]) == 0
    out = capsys.readouterr().out
    for s in allocator.strategies():
        assert s["name"] in out
        for o in s["options"]:
            assert o["name"] in out
    for col in ("type", "default", "unit", "meaning"):
        assert col in out
    assert "backends installed" in out and all(b in out for b in allocator.backends())


def test_strategies_unknown_name_lists_choices(capsys):
    assert main(["strategies", "nope"]) == 2
    err = capsys.readouterr().err
    assert "unknown strategy 'nope'" in err and "nonnegative_qp" in err


def test_option_help_points_to_strategies():
    for cmd in ("allocate", "hold", "simulate"):
        p = _cli(cmd, "--help")
        assert "eye-alloc strategies" in " ".join(p.stdout.split()), cmd


def test_head_gets_no_broken_pipe_traceback():
    # The reader is gone before the first write (as `| head -0`; `| head` is the same once its lines
    # are read), so every write fails with EPIPE, whatever the pipe buffer size.
    for args in (["strategies"], ["strategies", "--json"], ["allocate", "--torque", "1", "0", "0", "--json"]):
        proc = subprocess.Popen([sys.executable, "-m", "allocator.cli", *args], cwd=ROOT, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE)
        proc.stdout.close()
        err = proc.stderr.read().decode()
        proc.wait(timeout=120)
        assert "Traceback" not in err and "BrokenPipe" not in err, err
        assert proc.returncode != 0  # not a success: the output was cut


def test_simulate_summary_is_strict_json_with_reasons(tmp_path):
    prof = tmp_path / "p.csv"
    prof.write_text("t_s,horizontal_deg,vertical_deg\n0,0,0\n0.05,5,2\n0.1,10,4\n0.2,10,4\n")
    p = _cli("simulate", "--profile", str(prof), "--dt", "0.005", "--out", str(tmp_path / "s.csv"), "--no-plot")
    assert p.returncode == 0, p.stderr
    assert "NaN" not in p.stdout and "Infinity" not in p.stdout
    d = json.loads(p.stdout, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))
    assert d["final_on_axis_deg"] is None and d["final_off_axis_deg"] == [None, None, None]
    assert "no single intended axis" in d["null_reasons"]["final_on_axis_deg"]
    assert d["final_tracking_error_deg"] is not None  # defined values stay numbers


def test_dumps_never_writes_nan():
    text = dumps({"a": float("nan"), "b": [1.0, float("inf")], "c": {"d": -float("inf")}})
    d = json.loads(text)
    assert d == {"a": None, "b": [1.0, None], "c": {"d": None},
                 "null_reasons": {"a": "not a finite number", "b": "not a finite number",
                                  "c.d": "not a finite number"}}
