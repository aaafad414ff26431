"""One CLI allocation per process (a lab pipeline's loop) and ``import allocator`` load only what
they use: the heavy packages are imported where they are used (issue 24's cold start). Module sets,
not timings: timings are the benchmark's (``python -m benchmarks.coldstart``)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("cvxpy", "qpsolvers", "scipy.stats", "scipy.sparse", "matplotlib", "pyarrow", "dask", "distributed",
         "highspy", "fastapi")


def _loaded_after(code: str) -> set[str]:
    probe = (f"import sys, json\n{code}\n"
             f"print(json.dumps([m for m in {list(HEAVY)!r} if m in sys.modules]))")
    p = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, timeout=300,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert p.returncode == 0, p.stderr
    return set(json.loads(p.stdout.strip().splitlines()[-1]))


def test_import_allocator_loads_no_heavy_package():
    assert _loaded_after("import allocator") == set()


@pytest.mark.parametrize("argv", [["allocate", "--torque", "0", "0", "10"],
                                  ["allocate", "--torque", "0", "0", "10", "--gaze", "15", "-5", "--json"]])
def test_one_cli_allocation_loads_no_heavy_package(argv):
    code = ("import contextlib, io\nfrom allocator.cli import main\n"
            f"with contextlib.redirect_stdout(io.StringIO()):\n    assert main({argv!r}) == 0")
    assert _loaded_after(code) == set()


def test_a_qpsolvers_backend_loads_qpsolvers_only_when_asked_for():
    code = ("import allocator\nallocator.allocate([0, 0, 1], backend='daqp')")
    loaded = _loaded_after(code)
    assert "qpsolvers" in loaded and "cvxpy" not in loaded


def test_a_service_worker_starts_without_the_heavy_packages():
    # The app is built (routes, schemas, cost model) without any solver package beyond the default's.
    assert _loaded_after("from service.app import create_app\ncreate_app()") == {"fastapi"}
