"""POST /v1/allocate/sequence and temporal /v1/stream sessions: the library's answers, over a real
uvicorn and TestClient; the state across messages, after a reset and after a bad sample."""

from __future__ import annotations

import json

import numpy as np
import pytest
from websockets.sync.client import connect

from allocator.temporal import allocate_sequence

from ..allocator.temporal.sequences import pursuit, saccade
from .conftest import make_client

TEMPORAL = {"smoothing": 2.0, "rate_limit_N_per_s": 25.0, "activation_ms": "upat"}


@pytest.fixture(scope="module")
def client():
    with make_client() as c:
        yield c


def test_post_sequence_is_the_library_answer(client):
    T, gz, t = saccade(3, N=60)
    r = client.post("/v1/allocate/sequence", json={"torques": T.tolist(), "gazes_deg": gz.tolist(),
                                                   "times_s": t.tolist(), "temporal": TEMPORAL})
    assert r.status_code == 200, r.text
    d = r.json()
    lib = allocate_sequence(T, gazes=gz, times_s=t, **TEMPORAL)
    np.testing.assert_allclose(np.array(d["forces"]), lib.forces, rtol=0, atol=1e-12)
    assert d["status"] == lib.status.tolist() and d["switches"] == lib.switches
    assert d["limits"] == lib.to_dict()["limits"]
    w = client.post("/v1/allocate/sequence", json={"torques": T[:30].tolist(), "gazes_deg": gz[:30].tolist(),
                                                   "dt_s": 1e-3, "temporal": {"smoothing": 1.0}, "horizon": "whole"})
    assert w.status_code == 200, w.text
    assert w.json()["horizon"] == "whole"


@pytest.mark.parametrize("body,field", [
    ({"torques": [[0, 0, 1]] * 3, "temporal": {"rate_limit_N_per_s": 5.0}}, "times_s"),
    ({"torques": [[0, 0, 1]] * 3, "times_s": [0, 0.001, 0.001]}, "times_s[2]"),
    ({"torques": [[0, 0, 1]] * 3, "strategy": "pseudo_inverse"}, "strategy"),
    ({"torques": [[0, 0, 1]] * 3, "temporal": {"smoothing": -1}}, "temporal.smoothing"),
])
def test_bad_sequences_are_4xx_naming_the_field(client, body, field):
    r = client.post("/v1/allocate/sequence", json=body)
    assert 400 <= r.status_code < 500, r.text
    assert field in r.text


def _run_stream(send_text, recv_text, T, gz, t):
    """Config, then: sample 0, a bad sample, a block 1–29, a sample with a time not after the last,
    samples 30–34, a block 35–59; returns the good answers' tensions in order and the error count."""
    send = lambda m: send_text(json.dumps(m))  # noqa: E731
    recv = lambda: json.loads(recv_text())  # noqa: E731
    send({"type": "config", "temporal": TEMPORAL})
    cfg = recv()
    assert cfg["type"] == "config" and cfg["temporal"]["smoothing"] == 2.0, cfg
    rows, errors = [], 0
    send({"torque": T[0].tolist(), "gaze": gz[0].tolist(), "time_s": t[0]})
    send({"torque": [1, 2], "time_s": t[1]})  # bad: must not advance the state
    send({"torques": T[1:30].tolist(), "gazes_deg": gz[1:30].tolist(), "times_s": t[1:30].tolist()})
    send({"torque": T[30].tolist(), "gaze": gz[30].tolist(), "time_s": t[29]})  # bad: not after the last time
    for k in range(30, 35):
        send({"torque": T[k].tolist(), "gaze": gz[k].tolist(), "time_s": t[k]})
    send({"torques": T[35:].tolist(), "gazes_deg": gz[35:].tolist(), "times_s": t[35:].tolist()})
    for _ in range(10):
        m = recv()
        if m["type"] == "error":
            errors += 1
        elif m["type"] == "sample":
            rows.append([m["tensions"][k] for k in ("LR", "MR", "SR", "IR", "SO", "IO")])
        else:
            rows.extend(m["tensions"])
    send({"type": "reset"})
    assert recv()["type"] == "reset"
    send({"torques": T[:20].tolist(), "gazes_deg": gz[:20].tolist(), "times_s": t[:20].tolist()})
    after = recv()
    return np.array(rows), errors, np.array(after["tensions"])


def _check(rows, errors, after, T, gz, t):
    lib = allocate_sequence(T, gazes=gz, times_s=t, **TEMPORAL)
    assert errors == 2
    np.testing.assert_allclose(rows, lib.batch.tensions, rtol=0, atol=1e-12)
    np.testing.assert_allclose(after, lib.batch.tensions[:20], rtol=0, atol=1e-12)


def test_stream_sessions_continue_the_library_sequence(client):
    T, gz, t = pursuit(8, N=60)
    with client.websocket_connect("/v1/stream") as ws:
        _check(*_run_stream(ws.send_text, ws.receive_text, T, gz, t), T, gz, t)


def test_stream_sessions_on_a_real_server(live_server):
    T, gz, t = saccade(12, N=60)
    url = live_server.url.replace("http://", "ws://") + "/v1/stream"
    with connect(url, additional_headers=live_server.headers, open_timeout=30) as ws:
        _check(*_run_stream(ws.send, lambda: ws.recv(timeout=60), T, gz, t), T, gz, t)


def test_a_temporal_config_takes_only_the_bounded_qp(client):
    with client.websocket_connect("/v1/stream") as ws:
        ws.send_text(json.dumps({"type": "config", "strategy": "min_activation", "temporal": {"smoothing": 1}}))
        m = json.loads(ws.receive_text())
        assert m["type"] == "error" and "nonnegative_qp" in m["message"]


def test_stream_sessions_in_solver_processes(monkeypatch):
    """Every block in a killable solver process (nothing counts as cheap): the state is pickled there
    with the block and comes back advanced; the block with a time not after the last fails in the
    solver process and must leave the session's state as it was."""
    from service import costs

    monkeypatch.setattr(costs, "INLINE_S", -1.0)
    T, gz, t = saccade(21, N=60)
    with make_client() as c, c.websocket_connect("/v1/stream") as ws:
        _check(*_run_stream(ws.send_text, ws.receive_text, T, gz, t), T, gz, t)


def test_the_session_state_pickles_and_continues():
    import pickle

    from allocator.temporal import start_sequence

    T, gz, t = pursuit(22, N=40)
    st = start_sequence(**TEMPORAL)
    allocate_sequence(T[:15], gazes=gz[:15], times_s=t[:15], state=st)
    copy = pickle.loads(pickle.dumps(st))
    a = allocate_sequence(T[15:], gazes=gz[15:], times_s=t[15:], state=st)
    b = allocate_sequence(T[15:], gazes=gz[15:], times_s=t[15:], state=copy)
    np.testing.assert_array_equal(a.forces, b.forces)
    np.testing.assert_allclose(b.forces, allocate_sequence(T, gazes=gz, times_s=t, **TEMPORAL).forces[15:],
                               rtol=0, atol=1e-12)


def test_a_block_failing_after_its_solve_does_not_advance_the_state(solves_in_this_process, monkeypatch):
    """On the event loop the block runs on the session's state itself: a failure after the solve (here
    a non-finite answer, injected) must not leave the state advanced."""
    from service import adapter
    from service.errors import InputError

    T, gz, t = saccade(23, N=30)
    real = adapter.checked
    calls = {"n": 0}

    def fail_second(obj, req):
        calls["n"] += 1
        if calls["n"] == 2:
            raise InputError("torques", "injected failure after the solve")
        return real(obj, req)

    monkeypatch.setattr(adapter, "checked", fail_second)
    with make_client() as c, c.websocket_connect("/v1/stream") as ws:
        ws.send_text(json.dumps({"type": "config", "temporal": TEMPORAL}))
        assert json.loads(ws.receive_text())["type"] == "config"
        rows = []
        for blk, (a, b) in enumerate(((0, 10), (10, 20), (10, 20), (20, 30))):
            ws.send_text(json.dumps({"torques": T[a:b].tolist(), "gazes_deg": gz[a:b].tolist(),
                                     "times_s": t[a:b].tolist()}))
            m = json.loads(ws.receive_text())
            assert m["type"] == ("error" if blk == 1 else "block"), m
            if m["type"] == "block":
                rows.extend(m["tensions"])
    lib = allocate_sequence(T, gazes=gz, times_s=t, **TEMPORAL)
    np.testing.assert_allclose(np.array(rows), lib.batch.tensions, rtol=0, atol=1e-12)


def _tensions(ws, msg):
    ws.send_text(json.dumps(msg))
    return json.loads(ws.receive_text())


@pytest.mark.parametrize("where", ["solver_process", "event_loop"])
def test_a_failed_temporal_block_leaves_the_state_unchanged(monkeypatch, where):
    """A block that fails — killed at SOLVE_TIMEOUT_S in its solver process, or a non-finite answer
    after the solve on the event loop — answers an error, and the next block continues from the last
    good one, exactly as the library's sequence over the good samples only."""
    from service import adapter, dependencies
    from service.solver_pool import SolveKilled

    T, gz, t = saccade(5, N=80)
    with make_client() as c, c.websocket_connect("/v1/stream") as ws:
        assert _tensions(ws, {"type": "config", "temporal": TEMPORAL})["type"] == "config"
        first = _tensions(ws, {"torques": T[:30].tolist(), "gazes_deg": gz[:30].tolist(), "times_s": t[:30].tolist()})
        assert first["type"] == "block", first
        if where == "solver_process":
            class Killed:
                def run(self, *a, **k):
                    raise SolveKilled(0.0)

            monkeypatch.setattr(dependencies, "POOL", Killed())
            big = np.repeat(T[30:31], 1000, axis=0)
            bad = {"torques": big.tolist(), "gaze": {"horizontal_deg": 0, "vertical_deg": 0},
                   "times_s": (t[30] + 1e-4 * np.arange(1000) / 1000).tolist()}
            want = "solve_timeout"
        else:
            def poisoned(obj, req):
                raise adapter.NonFiniteResult("torques", "a poisoned answer (test)", kind="non_finite_result")

            monkeypatch.setattr(adapter, "checked", poisoned)
            bad = {"torques": T[30:40].tolist(), "gazes_deg": gz[30:40].tolist(), "times_s": t[30:40].tolist()}
            want = "non_finite_result"
        err = _tensions(ws, bad)
        assert err["type"] == "error" and err["error"] == want, err
        monkeypatch.undo()
        rest = _tensions(ws, {"torques": T[30:].tolist(), "gazes_deg": gz[30:].tolist(), "times_s": t[30:].tolist()})
        assert rest["type"] == "block", rest
    lib = allocate_sequence(T, gazes=gz, times_s=t, **TEMPORAL)
    np.testing.assert_allclose(np.vstack([first["tensions"], rest["tensions"]]), lib.batch.tensions, rtol=0, atol=1e-12)
