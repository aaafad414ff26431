"""Faults: a third-party QP backend that raises or returns garbage (a test double in the backend
registry), a failing reference solver, a solve over SOLVE_TIMEOUT_S, and SIGTERM during a request
on a real uvicorn.

A bad backend answer is never passed on: the library re-solves the row with its reference solver and
says so in ``backend`` ("reference:… (osqp failed)"); when nothing can solve, the request is a JSON
500 with an error id and no internals.
"""

from __future__ import annotations

import importlib
import json
import os
import signal
import threading
import time

import httpx
import numpy as np
import pytest

import allocator
from allocator.formulations import _qp_backends, _qp_engine, _qp_solve
from service import adapter
from service.schemas.errors import ErrorResponse

from .conftest import TestClient, create_app, make_client, start_live_server
from .test_bad_inputs import LEAK


TORQUE = [1.0, 0.2, -0.5]
GAZE = {"horizontal_deg": 12.0, "vertical_deg": -4.0}


def _garbage(kind):
    """A test double for the qpsolvers row solver ``(solver, G, T, w, l, u, a, tol) -> (F, attainable)``."""

    def row(solver, G, T, w, l, u, a, tol):
        m = w.size
        if kind == "raises":
            raise RuntimeError(f"{solver} crashed in /opt/solver/core.py")
        return {
            "nan": (np.full(m, np.nan), True),
            "inf": (np.full(m, np.inf), True),
            "wrong_shape": (np.zeros(m + 2), True),
            "out_of_bounds": (-np.ones(m), True),
            "in_bounds_but_wrong": (u.copy(), True),  # every muscle at its upper bound: G F ≠ T
            "not_an_array": ("optimal", True),
            "gives_up": (None, False),
        }[kind]

    return row


GARBAGE = ["raises", "nan", "inf", "wrong_shape", "out_of_bounds", "in_bounds_but_wrong", "not_an_array", "gives_up"]


@pytest.fixture(scope="module")
def reference():
    """What the project's own engine answers (backend dual_newton)."""
    return allocator.allocate(TORQUE, gaze=GAZE)


@pytest.mark.parametrize("kind", GARBAGE)
def test_library_falls_back_to_the_reference_and_says_so(monkeypatch, reference, kind):
    monkeypatch.setattr(_qp_backends, "_qpsolvers_row", _garbage(kind))
    r = allocator.allocate(TORQUE, gaze=GAZE, backend="osqp")
    assert r.backend.startswith("reference:") and r.backend.endswith("(osqp failed)"), r.backend
    assert r.status == "optimal"
    assert np.allclose(r.forces, reference.forces, atol=1e-7)
    # The reference may leave round-off below the zero bound (-7e-18 N seen); nothing more.
    assert np.all(np.isfinite(r.forces)) and np.all(r.forces >= -1e-12)


@pytest.mark.parametrize("kind", ["raises", "nan", "in_bounds_but_wrong"])
def test_api_falls_back_and_the_result_names_the_backend_that_answered(monkeypatch, reference, kind,
                                                                       solves_in_this_process):
    monkeypatch.setattr(_qp_backends, "_qpsolvers_row", _garbage(kind))
    c = make_client()
    r = c.post("/v1/allocate", json={"torque": TORQUE, "gaze": GAZE, "options": {"backend": "clarabel"}})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["backend"].startswith("reference:") and body["backend"].endswith("(clarabel failed)")
    assert body["status"] == "optimal" and body["certificate"] <= 1e-7
    assert [body["forces"][m] for m in body["muscles"]] == pytest.approx(reference.forces.tolist(), abs=1e-7)
    assert "crashed" not in r.text

    b = c.post("/v1/allocate/batch", json={"torques": [TORQUE, [0, 0, 1], [300, 0, 0]],
                                           "options": {"backend": "daqp"}}).json()
    assert b["n_reference"] == 3 and all(x.endswith("(daqp failed)") for x in b["backend"])
    assert b["status"] == ["optimal", "optimal", "unattainable"]


def test_a_healthy_backend_answers_itself(reference):
    # The contrast to the fallback: without the double, osqp's own answer is certified and used.
    r = make_client().post("/v1/allocate", json={"torque": TORQUE, "gaze": GAZE, "options": {"backend": "osqp"}})
    assert r.json()["backend"] == "osqp"


def test_cvxpy_raising_anything_falls_back(monkeypatch, reference, solves_in_this_process):
    def boom(*args):
        raise ValueError("cvxpy internal state is broken")

    monkeypatch.setattr(_qp_backends, "_cvxpy_row", boom)
    r = make_client().post("/v1/allocate", json={"torque": TORQUE, "gaze": GAZE, "options": {"backend": "cvxpy"}})
    assert r.status_code == 200 and r.json()["backend"].endswith("(cvxpy failed)"), r.text


def _error_500(r):
    assert r.status_code == 500, r.text
    body = r.json()
    ErrorResponse.model_validate(body)
    assert body["error"] == "internal_error" and len(body["error_id"]) == 32
    assert body["error_id"] in body["message"] and "server log" in body["message"]
    assert not LEAK.search(r.text), r.text
    return body


def test_when_the_reference_fails_too_the_answer_is_a_clear_json_500(monkeypatch, caplog, solves_in_this_process):
    monkeypatch.setattr(_qp_backends, "_qpsolvers_row", _garbage("raises"))

    def reference_fails(*args, **kwargs):
        raise FloatingPointError("reference blew up in /work/main/allocator/formulations/_qp_reference.py")

    monkeypatch.setattr(_qp_solve, "reference_row", reference_fails)
    c = make_client()
    with caplog.at_level("ERROR", logger="service.errors"):
        body = _error_500(c.post("/v1/allocate", json={"torque": TORQUE, "options": {"backend": "osqp"}}))
    assert "reference blew up" in caplog.text and body["error_id"] in caplog.text  # the log has it, the body not
    assert c.get("/healthz").status_code == 200


def test_when_the_engine_raises_the_answer_is_a_clear_json_500(monkeypatch, solves_in_this_process):
    def engine_fails(*args, **kwargs):
        raise np.linalg.LinAlgError("singular matrix")

    monkeypatch.setattr(_qp_engine, "solve_exact", engine_fails)
    c = make_client()
    # More rows than allocator._api.SMALL_BATCH: smaller batches take the library's fast path, not the engine.
    body = _error_500(c.post("/v1/allocate/batch", json={"torques": [TORQUE] * 20}))
    assert "singular" not in body["message"]
    assert c.post("/v1/allocate", json={"torque": TORQUE, "strategy": "pseudo_inverse"}).status_code == 200


#: A genuinely long request: min_activation by MILP (HiGHS, ~35 ms a row here) over 300 rows is several
#: CPU seconds, within the default COST_BUDGET_S, so it reaches a solver process.
LONG = {"torques": [[0.5, 0.1 * (i % 7), -0.3] for i in range(300)], "strategy": "min_activation",
        "options": {"method": "milp"}}


def _pid_gone(pid: int) -> bool:
    import os

    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    try:  # a zombie (killed, not yet reaped) uses no CPU either
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(") ", 1)[1][0] == "Z"
    except OSError:
        return True


def test_a_solve_over_the_time_limit_is_stopped_and_others_are_served():
    """A solve beyond SOLVE_TIMEOUT_S is answered 504 and its solver process is killed (the CPU is freed
    within a second of the deadline); meanwhile and afterwards the app answers other requests."""
    from service.solver_pool import POOL

    out: dict[str, object] = {}
    with TestClient(create_app(_settings(solve_timeout_s=1.0))) as c:  # one event loop for every request
        POOL.warm(1)  # the forkserver start is not part of the measured solve
        killed = POOL.killed
        slow = threading.Thread(target=lambda: out.update(
            slow=c.post("/v1/allocate/batch", json=LONG), t=time.monotonic()))
        t0 = time.monotonic()
        slow.start()
        time.sleep(0.3)
        # While the long solve runs in its process: health checks and quick solves are answered.
        assert c.get("/healthz").status_code == 200
        quick = c.post("/v1/allocate", json={"torque": [0.0, 0.0, 1.0]})
        assert quick.status_code == 200 and quick.json()["status"] == "optimal"
        assert slow.is_alive()  # answered while the long solve was still running
        slow.join(timeout=60)
        r = out["slow"]
        assert r.status_code == 504, r.text
        body = r.json()
        assert body["error"] == "solve_timeout" and "SOLVE_TIMEOUT_S" in body["message"] and "1 s" in body["message"]
        assert out["t"] - t0 < 1.0 + 2.0  # the deadline plus the process start, not the 10 s of the solve
        assert POOL.killed == killed + 1
        assert c.post("/v1/allocate", json={"torque": [0.0, 0.0, 1.0]}).status_code == 200


def test_a_killed_solve_stops_using_cpu():
    """The solver process of a timed-out solve is gone (or a zombie) right after the 504."""
    from service import solver_pool

    pids: list[int] = []
    real_worker = solver_pool._Worker

    class Spy(real_worker):  # records the pids of the solver processes started for this test
        def __init__(self, ctx):
            super().__init__(ctx)
            pids.append(self.process.pid)

    solver_pool.POOL.shutdown()  # no idle process: the request starts (and records) its own
    solver_pool._Worker = Spy
    try:
        c = make_client(solve_timeout_s=0.5)
        r = c.post("/v1/allocate/batch", json=LONG)
        assert r.status_code == 504, r.text
        assert pids and all(_pid_gone(p) for p in pids), pids
    finally:
        solver_pool._Worker = real_worker


def test_in_flight_solves_count_against_the_limit_and_readyz_says_busy():
    """With MAX_CONCURRENT_SOLVES long solves running, another long one is answered 503 at once
    (Retry-After), /readyz says not ready, quick solves on the loop still answer; all recovers after."""
    app = create_app(_settings(solve_timeout_s=3.0, max_concurrent_solves=1))
    out: dict[str, object] = {}
    with TestClient(app) as c:
        from service.solver_pool import POOL

        POOL.warm(1)
        t = threading.Thread(target=lambda: out.update(r=c.post("/v1/allocate/batch", json=LONG)))
        t.start()
        deadline = time.monotonic() + 10
        while not app.state.solve_slots.busy and time.monotonic() < deadline:
            time.sleep(0.01)
        r = c.post("/v1/allocate/batch", json=LONG)
        assert r.status_code == 503 and r.headers["retry-after"] == "5", r.text
        assert r.json()["error"] == "server_busy" and "MAX_CONCURRENT_SOLVES" in r.json()["message"]
        ready = c.get("/readyz")
        assert ready.status_code == 503 and "MAX_CONCURRENT_SOLVES" in ready.json()["problems"][-1]
        assert c.get("/healthz").status_code == 200
        assert c.post("/v1/allocate", json={"torque": [0.0, 0.0, 1.0]}).status_code == 200
        t.join(timeout=60)
        assert out["r"].status_code == 504
        assert app.state.solve_slots.busy == 0
        assert c.get("/readyz").status_code == 200


def test_a_500_closes_the_kept_alive_connection_and_the_next_request_works(tmp_path):
    """Real uvicorn: a 500 says ``Connection: close`` (it is not a dropped connection), the client's
    next request on its pool gets a fresh connection and an answer; HEAD /healthz and a POST without
    Content-Type work on the same server."""
    from .slow_app import FAILING_TORQUE

    server = start_live_server(tmp_path, app="tests.service.slow_app:create_app", SLOW_SOLVE_S="0")
    try:
        with httpx.Client(base_url=server.url, headers=server.headers, timeout=30) as c:
            assert c.post("/v1/allocate", json={"torque": TORQUE}).status_code == 200
            r = c.post("/v1/allocate", json={"torque": FAILING_TORQUE})
            _error_500(r)
            assert r.headers["connection"] == "close"
            ok = c.post("/v1/allocate", json={"torque": TORQUE})
            assert ok.status_code == 200 and ok.json()["status"] == "optimal"
            head = c.head("/healthz")
            assert head.status_code == 200 and head.content == b""
            raw = c.post("/v1/allocate", content=b'{"torque": [1, 0, 0]}')  # no Content-Type: read as JSON
            assert raw.status_code == 200 and "content-type" not in raw.request.headers, raw.text
    finally:
        server.stop()
    assert "injected failure" in server.log()  # the log has the traceback; the body had only the id


def test_a_500_carries_the_cors_headers(monkeypatch, solves_in_this_process):
    def boom(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(allocator, "allocate", boom)
    c = make_client(cors_origins=["http://lab.test"])
    r = c.post("/v1/allocate", json={"torque": TORQUE}, headers={"Origin": "http://lab.test"})
    _error_500(r)
    assert r.headers["access-control-allow-origin"] == "http://lab.test"
    assert r.headers["connection"] == "close"


def _write_to_stdout() -> str:
    # What HiGHS does: print to file descriptor 1, below Python's sys.stdout.
    os.write(1, b"HighsMipSolverData: progress\n")
    return "done"


def test_solver_processes_print_nothing_to_the_servers_stdout(capfd):
    from service.solver_pool import POOL

    assert POOL.run(_write_to_stdout, (), 60.0) == "done"
    c = make_client()
    r = c.post("/v1/allocate/batch", json={"torques": [TORQUE] * 5, "strategy": "min_activation",
                                           "options": {"method": "milp"}})
    assert r.status_code == 200, r.text
    out = capfd.readouterr().out
    assert "Highs" not in out, out


def test_a_large_invalid_body_is_validated_off_the_event_loop():
    """1.5 MB of invalid rows (seconds of validation) while /healthz keeps answering; then a 422."""
    body = json.dumps({"torques": [["a", "b", "c"]] * 90_000}).encode()
    out: dict[str, object] = {}
    with TestClient(create_app(_settings())) as c:
        t = threading.Thread(target=lambda: out.update(r=c.post(
            "/v1/allocate/batch", content=body, headers={"content-type": "application/json"})))
        t.start()
        answered_meanwhile = 0
        while t.is_alive():
            assert c.get("/healthz").status_code == 200
            answered_meanwhile += t.is_alive()
            time.sleep(0.05)
        t.join()
    r = out["r"]
    assert r.status_code == 422 and "270000 problems" in r.text.replace("269999 more problems", "270000 problems")
    assert answered_meanwhile >= 3  # health checks were answered while the body was being validated


def test_a_non_finite_result_is_a_422_naming_the_input(monkeypatch, solves_in_this_process):
    """A NaN or infinity anywhere in an answer is never sent (orjson would write null): the request is
    answered 422 non_finite_result, naming the input blamed and the outputs affected."""
    real = adapter.batch_arrays

    def poisoned(*a, **k):  # the library's arrays are read-only: poison the response fields
        d = real(*a, **k)
        d["residual_norm"] = d["residual_norm"].copy()
        d["residual_norm"][1] = np.inf
        return d

    monkeypatch.setattr(adapter, "batch_arrays", poisoned)
    c = make_client()
    r = c.post("/v1/allocate/batch", json={"torques": [TORQUE, TORQUE, TORQUE], "options": {"upper": 0.9}})
    assert r.status_code == 422, r.text
    body = r.json()
    assert body["error"] == "non_finite_result" and body["detail"][0]["field"] == "options"
    assert "residual_norm (row 1)" in body["message"] and "Infinity" in body["message"]
    real_one = adapter._allocation

    def poisoned_one(res):
        d = real_one(res)
        d["forces"]["SR"] = float("nan")
        return d

    monkeypatch.setattr(adapter, "_allocation", poisoned_one)
    r = c.post("/v1/allocate", json={"torque": TORQUE})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "torque", r.text
    assert "forces.SR" in r.json()["message"]


def _strict(text: str):
    def refuse(token):
        raise ValueError(f"non-finite JSON token {token}")

    return json.loads(text, parse_constant=refuse)


def test_no_answer_carries_a_non_finite_number_for_a_tiny_lambda():
    """The issue's case (an inline model with λ = 1e-300): whatever the library answers, the body is
    strict JSON on the single and the batch route, with a status for every row, or a 422."""
    from .test_bad_inputs import _model

    model = _model()
    for m in model["muscles"]:
        m["lambda"] = 1e-300
    c = make_client()
    for path, body in (("/v1/allocate", {"torque": TORQUE, "model": model}),
                       ("/v1/allocate/batch", {"torques": [TORQUE, [0, 0, 1]], "model": model})):
        r = c.post(path, json=body)
        assert r.status_code in (200, 422), r.text
        data = _strict(r.text)
        if r.status_code == 422:
            assert data["error"] in ("non_finite_result", "invalid_input", "validation_error")
            assert data["detail"][0]["field"].startswith("model")


def _settings(**kw):
    from service.settings import Settings

    return Settings(api_token=None, **kw)


def test_sigterm_lets_the_in_flight_request_finish(tmp_path):
    """Real uvicorn (the app with a solve slowed to 2 s): SIGTERM while a request is in flight → the
    request completes with 200, then the server exits 0 and no longer accepts connections."""
    marker = tmp_path / "solve-started"
    server = start_live_server(tmp_path, app="tests.service.slow_app:create_app", SLOW_SOLVE_S="2.0",
                               SLOW_MARKER=str(marker))
    out: dict[str, object] = {}

    def call():
        try:
            out["r"] = httpx.post(f"{server.url}/v1/allocate", json={"torque": TORQUE}, headers=server.headers,
                                  timeout=30)
        except httpx.HTTPError as exc:  # reported by the assertion below
            out["r"] = exc

    try:
        t = threading.Thread(target=call)
        t.start()
        deadline = time.monotonic() + 30
        while not marker.exists() and time.monotonic() < deadline:
            time.sleep(0.02)
        assert marker.exists(), server.log()
        server.process.send_signal(signal.SIGTERM)
        t.join(timeout=30)
        r = out["r"]
        assert isinstance(r, httpx.Response), f"{r!r}\n{server.log()}"
        assert r.status_code == 200 and r.json()["status"] == "optimal", r.text
        # uvicorn re-raises the captured signal once its graceful shutdown is done, so the process
        # ends as one killed by SIGTERM (exit status 143 in a shell or a container), not with 0.
        assert server.process.wait(timeout=30) == -signal.SIGTERM
    finally:
        server.stop()
    log = server.log()
    # In this order: shutdown began, the in-flight request was answered, then the app shut down.
    order = [log.index(s) for s in ("Shutting down", '"POST /v1/allocate HTTP/1.1" 200', "Application shutdown complete")]
    assert order == sorted(order), log
    assert "Traceback" not in log, log
    with pytest.raises(httpx.ConnectError):
        httpx.get(f"{server.url}/healthz", timeout=2)
