"""Fixtures for the service tests: an in-process app (TestClient) and a real uvicorn on 127.0.0.1."""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Self

import httpx
import pytest

with warnings.catch_warnings():
    # Starlette asks for httpx2 in TestClient; httpx works and is what the project pins.
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from service.app import create_app
from service.settings import Settings

ROOT = Path(__file__).resolve().parents[2]
TOKEN = "test-token-7f3a"


def make_client(**settings: Any) -> TestClient:
    """A TestClient over an app built with these settings (others default; API_TOKEN unset)."""
    settings.setdefault("api_token", None)
    # Server errors must come back as 500 responses, as a client would see them.
    return TestClient(create_app(Settings(**settings)), raise_server_exceptions=False)


@pytest.fixture
def solves_in_this_process(monkeypatch):
    """Every solve on the event loop of this process, none in a solver process: for tests that inject a
    fault into the library with monkeypatch, which a solver process (a separate interpreter) would not see."""
    from service import costs

    monkeypatch.setattr(costs, "INLINE_S", math.inf)
    monkeypatch.setattr(costs, "INLINE_BYTES", math.inf)


@pytest.fixture(scope="module")
def client() -> TestClient:
    return make_client()


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class LiveServer:
    url: str
    token: str
    process: subprocess.Popen
    log_path: Path

    @property
    def headers(self) -> dict[str, str]:
        return {"Authorization": f"Bearer {self.token}"}

    def stop(self, timeout: float = 20.0) -> int:
        """SIGINT (what Ctrl-C and `docker stop`'s SIGTERM both trigger in uvicorn) and wait."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        return self.process.returncode

    def log(self) -> str:
        return self.log_path.read_text(errors="replace")


def start_live_server(tmp_path: Path, app: str = "service.app:create_app", **env: str) -> LiveServer:
    """Start `python -m uvicorn service.app:create_app --factory` (as `make serve` does; ``app``: another
    factory, e.g. a test double) on a free 127.0.0.1 port with a bearer token, and wait until /healthz answers."""
    port = free_port()
    log_path = tmp_path / f"uvicorn-{port}.log"
    full_env = {**os.environ, "API_TOKEN": TOKEN, "PYTHONUNBUFFERED": "1", **env}
    for name in ("HOST", "PORT", "WORKERS", "BATCH_LIMIT", "BODY_LIMIT_BYTES", "DEFAULT_MODEL", "CORS_ORIGINS",
                 "SOLVE_TIMEOUT_S", "COST_BUDGET_S", "MAX_CONCURRENT_SOLVES", "MEMORY_BUDGET_BYTES",
                 "SOLVER_MEMORY_LIMIT_BYTES"):
        if name not in env:
            full_env.pop(name, None)
    log = log_path.open("wb")
    proc = subprocess.Popen(
        [sys.executable, "-m", "uvicorn", app, "--factory",
         "--host", "127.0.0.1", "--port", str(port)],
        cwd=ROOT, env=full_env, stdout=log, stderr=subprocess.STDOUT,
    )
    url = f"http://127.0.0.1:{port}"
    server = LiveServer(url=url, token=TOKEN, process=proc, log_path=log_path)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"uvicorn exited with {proc.returncode}:\n{server.log()}")
        try:
            if httpx.get(f"{url}/healthz", timeout=1.0).status_code == 200:
                return server
        except httpx.HTTPError:
            pass
        time.sleep(0.1)
    server.stop()
    raise RuntimeError(f"uvicorn did not answer /healthz within 60 s:\n{server.log()}")


@pytest.fixture(scope="module")
def live_server(tmp_path_factory: pytest.TempPathFactory):
    server = start_live_server(tmp_path_factory.mktemp("live"))
    yield server
    server.stop()


_POLLER = r"""
import json, sys, threading, time
import httpx
url, stop = sys.argv[1], threading.Event()
threading.Thread(target=lambda: (sys.stdin.read(), stop.set()), daemon=True).start()
worst, times, failures = 0.0, [], 0
with httpx.Client(timeout=30) as c:
    while not stop.is_set():
        t0 = time.monotonic()
        try:
            ok = c.get(url + "/healthz").status_code == 200
        except httpx.HTTPError:
            ok = False
        t1 = time.monotonic()
        if not times:
            print("ready", flush=True)
        failures += not ok
        worst, times = max(worst, t1 - t0), times + [t1]
        stop.wait(0.05)
print(json.dumps({"worst": worst, "times": times, "failures": failures}), flush=True)
"""


class Healthz:
    """Polls ``url``/healthz every 50 ms from **another process** while the ``with`` block runs: ``worst``
    is the slowest answer (s), ``times`` when each came (``time.monotonic``, system-wide on Linux),
    ``failures`` the non-200s. A separate process, so that the client's own work (encoding big bodies,
    decoding big answers: this process's GIL) does not count as the server's stall."""

    def __init__(self, url: str):
        self.url, self.worst, self.times, self.failures = url, 0.0, [], 0
        self._proc: subprocess.Popen | None = None

    def __enter__(self) -> Self:
        self._proc = subprocess.Popen([sys.executable, "-c", _POLLER, self.url], stdin=subprocess.PIPE,
                                      stdout=subprocess.PIPE, text=True, cwd=ROOT)
        assert self._proc.stdout is not None
        line = self._proc.stdout.readline()  # its first /healthz answered: polling has begun
        assert line.strip() == "ready", line
        return self

    def __exit__(self, *exc: object) -> None:
        assert self._proc is not None
        out, _ = self._proc.communicate("", timeout=120)
        d = json.loads(out.strip().splitlines()[-1])
        self.worst, self.times, self.failures = d["worst"], d["times"], d["failures"]
