"""Solves run off the event loop: while one is in progress, the same app keeps answering."""

from __future__ import annotations

import threading

from service import adapter
from service.settings import Settings

from .conftest import TestClient, create_app


def test_other_requests_are_served_while_a_solve_is_running(monkeypatch):
    started, release = threading.Event(), threading.Event()
    real = adapter.allocate_one

    def blocked_solve(req, default_model):
        started.set()
        # Hold the worker thread until the test has been answered elsewhere (bounded, never hangs).
        release.wait(timeout=30)
        return real(req, default_model)

    monkeypatch.setattr(adapter, "allocate_one", blocked_solve)
    results = {}
    with TestClient(create_app(Settings(api_token=None))) as client:  # one event loop for every request
        worker = threading.Thread(
            target=lambda: results.setdefault("slow", client.post("/v1/allocate", json={"torque": [1, 0, 0]})))
        worker.start()
        assert started.wait(timeout=30)
        assert client.get("/healthz").status_code == 200
        fast = client.post("/v1/compare", json={"torques": [[0, 0, 1]]})
        assert fast.status_code == 200
        assert not release.is_set() and worker.is_alive()  # answered while the first solve was still held
        release.set()
        worker.join(timeout=30)
    assert results["slow"].status_code == 200 and results["slow"].json()["status"] == "optimal"
