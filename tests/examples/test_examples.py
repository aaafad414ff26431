"""Every script in examples/ runs and prints what it says: the HTTP client against a real uvicorn, the
batch comparison into a scratch directory, the container run (its commands always; the containers
themselves when EYE_ALLOC_CONTAINER_TEST=1 and a Docker/Podman engine can build the image)."""

from __future__ import annotations

import csv
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


def _run(args, cwd=ROOT, env=None, timeout=600):
    full = {**os.environ, "PYTHONPATH": str(ROOT), **(env or {})}
    return subprocess.run(args, cwd=cwd, env=full, capture_output=True, text=True, timeout=timeout)


def test_examples_folder_lists_every_script():
    scripts = sorted(p.name for p in EXAMPLES.iterdir() if p.suffix in (".py", ".sh"))
    assert scripts == ["batch_compare.py", "container_run.sh", "http_client.py"]
    readme = (EXAMPLES / "README.md").read_text(encoding="utf-8")
    assert all(f"[`{s}`]({s})" in readme for s in scripts)


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    from tests.service.conftest import start_live_server

    server = start_live_server(tmp_path_factory.mktemp("examples-live"))
    yield server
    server.stop()


def test_http_client_against_a_live_server(live):
    p = _run([sys.executable, str(EXAMPLES / "http_client.py"), live.url], env={"API_TOKEN": live.token})
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[0] == f"service {live.url}: ok"
    # The README's HTTP example, the same torque and gaze.
    assert lines[1] == "10 N·mm adduction at h = 15°, v = -5°: optimal, active MR, SR, IR, SO"
    assert lines[2].split() == ["LR", "0.0000", "MR", "0.7513", "SR", "0.1043", "IR", "0.0489", "SO", "0.0602",
                                "IO", "0.0000", "(N)"]
    assert lines[3] == "5 N·mm abduction along a horizontal sweep (5 rows, nonnegative_qp):"
    rows = [ln.split() for ln in lines[5:]]
    assert [r[0] for r in rows] == ["-20", "-10", "+0", "+10", "+20"] and len(rows) == 5
    assert all(r[-1] == "optimal" for r in rows)
    lr = [float(r[1]) for r in rows]  # the abductor carries the abduction
    assert all(t > 0.1 for t in lr)


def test_http_client_reports_a_refusal_in_the_services_words(live):
    p = _run([sys.executable, str(EXAMPLES / "http_client.py"), live.url], env={"API_TOKEN": "wrong"})
    assert p.returncode == 1
    assert re.search(r"/v1/allocate: HTTP 401 \w+: ", p.stderr), p.stderr


def test_batch_compare_writes_the_run_and_prints_its_summary(tmp_path):
    p = _run([sys.executable, str(EXAMPLES / "batch_compare.py"), str(tmp_path / "run"), "300"])
    assert p.returncode == 0, p.stderr
    from allocator.comparison import default_strategies

    labels = list(default_strategies())
    lines = p.stdout.splitlines()
    assert lines[0] == f"300 requests × {len(labels)} strategies → 9 files in {tmp_path / 'run'}/"
    with open(tmp_path / "run" / "summary.csv", encoding="utf-8") as f:
        summary = {r["strategy"]: r for r in csv.DictReader(f)}
    printed = {ln.split()[0]: ln.split()[1:] for ln in lines[3:]}
    assert list(printed) == labels
    for s, (residual, mean_res, negative, effort, _us) in printed.items():
        assert residual == f"{float(summary[s]['frac_residual']):.1%}"
        assert float(mean_res) == pytest.approx(float(summary[s]["residual_mean"]), rel=1e-3, abs=1e-12)
        assert negative == f"{float(summary[s]['frac_negative']):.1%}"
        assert float(effort) == pytest.approx(float(summary[s]["effort_mean"]), rel=1e-3)
    # The bounded strategies never push; the pseudo-inverse's minimum-norm answer does.
    assert all(printed[s][2] == "0.0%" for s in labels if s != "pseudo_inverse")
    for name in ("requests.csv", "results.parquet", "results.csv", "summary.md", "manifest.json", "tensions.png"):
        assert (tmp_path / "run" / name).is_file()


def test_container_run_commands(tmp_path):
    script = EXAMPLES / "container_run.sh"
    assert _run(["bash", "-n", str(script)]).returncode == 0
    p = _run(["bash", str(script)], env={"DRY_RUN": "1", "ENGINE": "podman", "PORT": "8123", "OUT": "runs/x"})
    assert p.returncode == 0, p.stderr
    cmds = [ln[2:] for ln in p.stdout.splitlines() if ln.startswith("+ ")]
    assert cmds[0] == "podman build -f docker/Dockerfile -t eye-alloc ."
    assert cmds[1].startswith("podman run -d --rm --name eye-alloc-example -p 127.0.0.1:8123:8000 --read-only")
    assert cmds[2] == "python3 examples/http_client.py http://127.0.0.1:8123"
    assert cmds[4].endswith("eye-alloc eye-alloc compare --suite primitives --out /out/primitives -q")
    assert not (ROOT / "runs" / "x").exists()  # a dry run touches nothing
    # The files the commands name exist and say what the script assumes.
    dockerfile = (ROOT / "docker" / "Dockerfile").read_text(encoding="utf-8")
    assert "EXPOSE 8000" in dockerfile and "HEALTHCHECK" in dockerfile


@pytest.mark.skipif(os.environ.get("EYE_ALLOC_CONTAINER_TEST") != "1",
                    reason="builds and runs containers: set EYE_ALLOC_CONTAINER_TEST=1 (and ENGINE=podman if needed)")
def test_container_run_for_real():
    engine = os.environ.get("ENGINE", "docker")
    assert shutil.which(engine), f"{engine} not found"
    p = _run(["bash", str(EXAMPLES / "container_run.sh")], env={"OUT": "runs/container-test"}, timeout=3600)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    assert "summary.md" in p.stdout and "service http://127.0.0.1:" in p.stdout
