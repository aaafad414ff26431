"""A bad environment variable stops ``make serve`` / ``python -m service`` with one line naming it."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from pydantic import ValidationError

from service.settings import Settings
from service.settings_errors import accepted, describe

ROOT = Path(__file__).resolve().parents[2]


def _run(**env: str) -> subprocess.CompletedProcess:
    clean = {k: v for k, v in os.environ.items() if k not in Settings.model_fields and k.upper() not in
             {f.upper() for f in Settings.model_fields}}
    return subprocess.run([sys.executable, "-m", "service"], cwd=ROOT, env={**clean, **env}, capture_output=True,
                          text=True, timeout=60)


@pytest.mark.parametrize(("name", "value", "range_text"), [
    ("PORT", "abc", "an integer from 1 to 65535"),
    ("BATCH_LIMIT", "2000000", "an integer from 1 to 1000000"),
    ("SOLVE_TIMEOUT_S", "0", "a number > 0 and ≤ 3600"),
])
def test_python_m_service_prints_one_line_and_exits_2(name, value, range_text):
    p = _run(**{name: value})
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert "Traceback" not in p.stderr and name.lower() not in lines[0]
    assert f"{name}='{value}' is invalid" in lines[0] and range_text in lines[0]


def test_make_serve_goes_through_the_check():
    serve = re.search(r"^serve:.*\n((?:\t.*\n)+)", (ROOT / "Makefile").read_text(), re.M).group(1)
    assert "-m service" in serve and "uvicorn" not in serve


def test_describe_names_every_variable_on_one_line(monkeypatch):
    monkeypatch.setenv("WORKERS", "0")
    monkeypatch.setenv("DEFAULT_MODEL", "nope")
    with pytest.raises(ValidationError) as e:
        Settings()
    text = describe(e.value, Settings)
    assert "\n" not in text
    assert "WORKERS='0' is invalid: expected an integer from 1 to 64" in text
    assert "DEFAULT_MODEL='nope' is invalid: unknown model 'nope'; bundled models:" in text
    assert accepted(Settings, "body_limit_bytes") == "an integer ≥ 1024"


def test_a_busy_port_is_one_line_and_exit_1_before_any_warm_up():
    """``make serve`` with the port taken: said at once, before the app (and the kernels' warm-up)
    starts; uvicorn alone would report it only after its start-up has run."""
    import socket

    with socket.socket() as holder:
        holder.bind(("127.0.0.1", 0))
        holder.listen()
        port = holder.getsockname()[1]
        p = _run(HOST="127.0.0.1", PORT=str(port), WORKERS="1")
    assert p.returncode == 1, p.stderr
    lines = p.stderr.strip().splitlines()
    assert lines == [f"service: port {port} on 127.0.0.1 is already in use (another server?); set PORT to a free one"]
    assert "compiled kernels" not in p.stderr + p.stdout


def test_the_port_check_passes_a_free_port_and_names_a_bad_host():
    import socket

    from service.__main__ import port_problem

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        free = s.getsockname()[1]
    assert port_problem("127.0.0.1", free) is None
    assert "is not an address" in port_problem("no-such-host.invalid", free)
