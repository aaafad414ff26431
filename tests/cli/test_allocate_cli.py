"""`eye-alloc allocate`: table, JSON, errors; also through the installed console script."""

import json
import subprocess
import sys
from pathlib import Path

from allocator.cli import main


def test_table_output(capsys):
    assert main(["allocate", "--torque", "0", "0", "10"]) == 0
    out = capsys.readouterr().out
    for word in ("LR", "MR", "SR", "IR", "SO", "IO", "status: optimal", "residual torque"):
        assert word in out


def test_json_output_with_gaze_and_options(capsys):
    code = main(["allocate", "--torque", "5", "0", "0", "--strategy", "pseudo_inverse", "--gaze", "10", "5",
                 "-o", "group=elevation", "--json"])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    assert d["strategy"] == "pseudo_inverse" and d["gaze"] == {"horizontal_deg": 10.0, "vertical_deg": 5.0}
    assert d["options"] == {"group": "elevation"}
    assert abs(d["forces"]["MR"]) < 1e-12


def test_model_file_and_left_eye(tmp_path, capsys):
    from allocator import EyeModel

    p = tmp_path / "m.json"
    p.write_text(json.dumps(EyeModel.named("volkmann").to_dict()))
    assert main(["allocate", "--torque", "0", "0", "-5", "--model", str(p), "--eye", "left", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["model"] == "volkmann" and d["eye"] == "left"
    # For a left eye −z is adduction: the MR pulls.
    assert d["forces"]["MR"] > 0.1


def test_errors_exit_2_with_field(capsys):
    assert main(["allocate", "--torque", "0", "0", "1", "-o", "group=squint", "--strategy", "pseudo_inverse"]) == 2
    err = capsys.readouterr().err
    assert "options.group" in err and "adduction" in err
    assert main(["allocate", "--torque", "0", "0", "1", "-o", "novalue"]) == 2


def test_console_script_installed():
    exe = Path(sys.executable).with_name("eye-alloc")
    out = subprocess.run([str(exe), "allocate", "--torque", "0", "0", "3", "--json"], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["status"] == "optimal"
