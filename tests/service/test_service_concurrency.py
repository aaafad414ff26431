"""Long solves run off the event loop (in a solver process): while one is in progress, the same app
keeps answering, and quick solves (on the loop) are not held up behind it."""

from __future__ import annotations

import threading
import time

from service.settings import Settings
from service.solver_pool import POOL

from .conftest import TestClient, create_app

#: min_activation by MILP over 30 rows: one to a few CPU seconds (machine load), in a solver process.
LONG = {"torques": [[0.5, 0.1 * (i % 7), -0.3] for i in range(30)], "strategy": "min_activation",
        "options": {"method": "milp"}}


def test_other_requests_are_served_while_a_solve_is_running():
    results: dict[str, object] = {}
    with TestClient(create_app(Settings(api_token=None))) as client:  # one event loop for every request
        POOL.warm(1)
        worker = threading.Thread(target=lambda: results.update(
            slow=client.post("/v1/allocate/batch", json=LONG), done=time.monotonic()))
        worker.start()
        time.sleep(0.3)
        assert client.get("/healthz").status_code == 200
        fast = client.post("/v1/compare", json={"torques": [[0, 0, 1]]})
        assert fast.status_code == 200
        answered = time.monotonic()
        worker.join(timeout=120)
    assert results["slow"].status_code == 200, results["slow"].text
    assert answered < results["done"]  # answered while the long solve was still running
    assert results["slow"].json()["status_counts"] == {"optimal": 30}
