"""Every CLI error is one line on stderr with exit status 2, warnings one line too (issue 21)."""

from pathlib import Path

import pytest

from allocator.cli import main

UPAT = Path(__file__).resolve().parents[1] / "data" / "upat" / "UPAT_Eye_Model_Passive_Pulleys_v3.osim"


def _run(argv, capsys):
    code = main(argv)
    err = capsys.readouterr().err
    return code, err


@pytest.mark.parametrize("make, words", [
    (lambda d: (d / "adir").mkdir() or "adir", "is a directory"),
    (lambda d: (d / "bad.json").write_bytes(b"\xff\xfe\x00bad") and "bad.json", "not UTF-8"),
    (lambda d: (d / "bad.osim").write_bytes(b"\xff\xfe<x") and "bad.osim", "not valid XML"),
    (lambda d: (d / "m.json").write_text("{") and "m.json", "not valid JSON"),
    (lambda d: "nosuch.json", "no such file"),
    (lambda d: "nosuch", "valid choices"),
])
def test_bad_model_arguments_are_one_line_with_status_2(tmp_path, monkeypatch, capsys, make, words):
    monkeypatch.chdir(tmp_path)
    name = make(tmp_path)
    code, err = _run(["allocate", "--torque", "0", "0", "1", "--model", name], capsys)
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("eye-alloc: error:") and words in err
    assert "Traceback" not in err


def test_a_bundled_name_wins_over_a_file_of_that_name_with_a_warning(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "upat").write_text("not a model")
    code, err = _run(["allocate", "--torque", "0", "0", "1", "--model", "upat"], capsys)
    assert code == 0
    assert err.count("\n") == 1 and "eye-alloc: warning:" in err and "bundled model 'upat' is used" in err
    assert "./upat" in err
    # Written as a path, the file is used (and, not being a model, refused in one line).
    code, err = _run(["allocate", "--torque", "0", "0", "1", "--model", "./upat"], capsys)
    assert code == 2 and err.count("\n") == 1 and err.startswith("eye-alloc: error:")


@pytest.mark.parametrize("out", ["/proc/forbidden", "/proc/forbidden/deeper"])
def test_an_output_directory_that_cannot_be_made_is_one_line(tmp_path, capsys, out):
    code, err = _run(["compare", "--suite", "primitives", "--out", out, "-q"], capsys)
    assert code == 2 and err.count("\n") == 1 and err.startswith("eye-alloc: error:") and "/proc/forbidden" in err


def test_the_osim_plugin_warning_is_one_clean_line(capsys):
    code, err = _run(["allocate", "--torque", "0", "0", "1", "--model", str(UPAT)], capsys)
    assert code == 0
    lines = [x for x in err.splitlines() if x]
    assert len(lines) == 1 and lines[0].startswith("eye-alloc: warning:") and "FixationController" in lines[0]
    assert ".py" not in lines[0] and "warnings.warn" not in err
