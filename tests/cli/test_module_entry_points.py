"""``python -m allocator`` works like ``eye-alloc``; ``python -m service --help`` prints help (the
settings it reads) and exits instead of starting a server; an unknown argument is an error."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def _run(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=timeout, env=ENV, cwd=ROOT)


def test_python_m_allocator_is_eye_alloc():
    help_text = _run("-m", "allocator", "--help")
    assert help_text.returncode == 0 and help_text.stdout.startswith("usage: eye-alloc")
    out = _run("-m", "allocator", "allocate", "--torque", "0", "0", "10", "--json")
    assert out.returncode == 0, out.stderr
    body = json.loads(out.stdout)
    assert body["status"] == "optimal" and "solve_time_s" in body


def test_python_m_service_help_prints_the_settings_and_exits():
    out = _run("-m", "service", "--help", timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("usage: python -m service")
    for var in ("HOST", "PORT", "WORKERS", "COST_BUDGET_S", "MAX_CONCURRENT_SOLVES", "DEFAULT_MODEL"):
        assert f"\n  {var} " in out.stdout, var
    bad = _run("-m", "service", "--port", "1", timeout=60)
    assert bad.returncode == 2 and "unrecognized arguments" in bad.stderr
