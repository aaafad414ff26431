"""WebSocket /v1/stream: a real client (websockets) against a real uvicorn on a loopback port, and the
same protocol through TestClient. Every answer is checked against the library's own batch call."""

from __future__ import annotations

import json

import numpy as np
import pytest
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

import allocator

from .conftest import make_client


def _ws_url(server) -> str:
    return server.url.replace("http://", "ws://") + "/v1/stream"


def _recv(ws) -> dict:
    return json.loads(ws.recv(timeout=30))


def test_a_session_on_a_real_server_answers_in_order_and_survives_bad_samples(live_server):
    rng = np.random.default_rng(5)
    T = rng.uniform(-3, 3, size=(40, 3))
    G = rng.uniform(-30, 30, size=(40, 2))
    lib = allocator.allocate_batch(T, gazes=G, strategy="pseudo_inverse")
    with connect(_ws_url(live_server), additional_headers=live_server.headers, open_timeout=30) as ws:
        ws.send(json.dumps({"type": "config", "strategy": "pseudo_inverse"}))
        cfg = _recv(ws)
        assert cfg["type"] == "config" and cfg["seq"] == 0 and cfg["muscles"] == ["LR", "MR", "SR", "IR", "SO", "IO"]
        # Pipelined: everything is sent before anything is read; the answers come back in order.
        ws.send(json.dumps({"torque": T[0].tolist(), "gaze": G[0].tolist(), "id": "s0"}))
        ws.send(json.dumps({"torque": [1, 2], "id": "bad"}))  # a bad sample
        ws.send("{not json")
        ws.send(json.dumps({"torques": T[1:].tolist(), "gazes_deg": G[1:].tolist(), "id": "b1"}))
        ws.send(json.dumps({"torque": [float("nan"), 0, 0]}))
        one, bad, garbled, block, nan = (_recv(ws) for _ in range(5))
    assert one["type"] == "sample" and one["seq"] == 1 and one["id"] == "s0"
    assert [one["tensions"][m] for m in cfg["muscles"]] == pytest.approx(lib.tensions[0].tolist(), abs=1e-12)
    assert one["status"] == lib.status[0] and one["residual_norm"] == pytest.approx(lib.residual_norm[0], abs=1e-12)
    assert bad["type"] == "error" and bad["seq"] == 2 and bad["id"] == "bad"
    assert bad["error"] == "validation_error" and "torques[0]" in bad["message"] and "at least 3" in bad["message"]
    assert garbled["type"] == "error" and "not valid JSON" in garbled["message"]
    assert block["type"] == "block" and block["seq"] == 4 and block["id"] == "b1"
    assert np.allclose(block["tensions"], lib.tensions[1:], atol=1e-12, rtol=0)
    assert block["status"] == lib.status[1:].tolist()
    assert np.allclose(block["residual_torque"], lib.residual[1:], atol=1e-12)
    assert nan["type"] == "error" and "finite" in nan["message"]


def test_a_real_server_refuses_an_unauthenticated_stream_with_401(live_server):
    for headers in ({}, {"Authorization": "Bearer wrong"}):
        with pytest.raises(InvalidStatus) as info:
            connect(_ws_url(live_server), additional_headers=headers, open_timeout=30)
        r = info.value.response
        assert r.status_code == 401 and json.loads(r.body)["error"] == "unauthorized"
        assert r.headers["WWW-Authenticate"] == "Bearer"


def test_close_on_error_ends_the_stream_after_the_error_message():
    c = make_client()
    with c.websocket_connect("/v1/stream") as ws:
        ws.send_json({"type": "config", "close_on_error": True})
        assert ws.receive_json()["close_on_error"] is True
        ws.send_json({"torque": [1, 0, 0], "gaze": [0, 0]})
        assert ws.receive_json()["status"] == "optimal"
        ws.send_json({"torque": [5000, 0, 0]})
        err = ws.receive_json()
        assert err["type"] == "error" and "1000" in err["message"]
        msg = ws.receive()
        assert msg["type"] == "websocket.close" and msg["code"] == 1007


def test_a_bad_config_is_reported_and_the_old_one_kept():
    c = make_client()
    with c.websocket_connect("/v1/stream") as ws:
        ws.send_json({"type": "config", "strategy": "nope"})
        err = ws.receive_json()
        assert err["type"] == "error" and "pseudo_inverse" in err["message"]
        ws.send_json({"type": "config", "options": {"upper": 0.5}, "colour": "red"})
        assert "colour" in ws.receive_json()["message"]
        ws.send_json({"type": "config", "options": {"upper": 0.5}})
        assert ws.receive_json()["type"] == "config"
        ws.send_json({"torque": [0.2, 0, 0]})
        r = ws.receive_json()
        assert r["status"] == "optimal" and max(r["tensions"].values()) <= 0.5 + 1e-9
        ws.send_json({"type": "unknown"})
        assert "valid choices" in ws.receive_json()["message"]
        ws.send_bytes(b'{"torque": [0.2, 0, 0]}')  # a binary frame is JSON too
        assert ws.receive_json()["status"] == "optimal"
        ws.send_bytes(b"\xff\xfe")
        assert "UTF-8" in ws.receive_json()["message"]
        ws.send_json({"type": "close"})
        assert ws.receive()["code"] == 1000


def test_a_block_over_the_row_limit_is_refused_with_the_limit():
    from service.routers.stream import STREAM_BLOCK_ROWS

    c = make_client()
    with c.websocket_connect("/v1/stream") as ws:
        ws.send_json({"torques": [[0.1, 0, 0]] * (STREAM_BLOCK_ROWS + 1)})
        err = ws.receive_json()
        assert err["type"] == "error" and str(STREAM_BLOCK_ROWS) in err["message"]
        ws.send_json({"torques": [[0.1, 0, 0]] * 500, "strategy": "min_activation", "options": {"method": "milp"}})
        err = ws.receive_json()
        assert err["error"] == "over_cost_budget", err
        ws.send_json({"torques": [[0.1, 0, 0]] * 3})
        assert ws.receive_json()["status"] == ["optimal"] * 3


def test_a_browser_page_from_another_origin_is_refused_with_403(live_server):
    host = live_server.url.removeprefix("http://")
    with pytest.raises(InvalidStatus) as info:
        connect(_ws_url(live_server), additional_headers={**live_server.headers, "Origin": "http://evil.test"},
                open_timeout=30)
    r = info.value.response
    assert r.status_code == 403
    body = json.loads(r.body)
    assert body["error"] == "forbidden_origin" and "CORS_ORIGINS" in body["message"] and body["detail"] == []
    # The server's own page (same host and port) and a client without Origin (not a browser) are served.
    for extra in ({"Origin": f"http://{host}"}, {}):
        with connect(_ws_url(live_server), additional_headers={**live_server.headers, **extra}, open_timeout=30) as ws:
            ws.send(json.dumps({"torque": [1, 0, 0]}))
            assert _recv(ws)["type"] == "sample"


def test_an_origin_in_cors_origins_may_stream():
    from service.routers.stream import origin_allowed

    assert origin_allowed("http://lab.test", "127.0.0.1:8000", ["http://lab.test"])
    assert not origin_allowed("http://lab.test.evil", "127.0.0.1:8000", ["http://lab.test"])
    assert not origin_allowed("null", "127.0.0.1:8000", [])
    assert origin_allowed("http://127.0.0.1:8000", "127.0.0.1:8000", [])
    assert not origin_allowed("http://127.0.0.1:8001", "127.0.0.1:8000", [])
    c = make_client(cors_origins=["http://lab.test"])
    with c.websocket_connect("/v1/stream", headers={"Origin": "http://lab.test"}) as ws:
        ws.send_text(json.dumps({"torque": [1, 0, 0]}))
        assert json.loads(ws.receive_text())["type"] == "sample"


def test_an_unknown_websocket_path_is_refused_with_the_error_body(live_server):
    with pytest.raises(InvalidStatus) as info:
        connect(live_server.url.replace("http://", "ws://") + "/v1/nope", additional_headers=live_server.headers,
                open_timeout=30)
    r = info.value.response
    assert r.status_code == 403
    body = json.loads(r.body)
    assert body["error"] == "not_found" and "/v1/stream" in body["message"]


def test_a_non_finite_id_is_refused_and_the_config_answer_echoes_its_id():
    c = make_client()
    with c.websocket_connect("/v1/stream") as ws:
        ws.send_text(json.dumps({"type": "config", "strategy": "pseudo_inverse", "id": "cfg-1"}))
        cfg = json.loads(ws.receive_text())
        assert cfg["type"] == "config" and cfg["id"] == "cfg-1"
        for raw in ('{"torque": [1, 0, 0], "id": NaN}', '{"torque": [1, 0, 0], "id": 1e400}',
                    '{"torque": [1, 0, 0], "id": -Infinity}'):
            ws.send_text(raw)
            err = json.loads(ws.receive_text())
            assert err["type"] == "error" and err["id"] is None and err["message"].startswith("id: must be a finite")
        ws.send_text('{"torque": [1, 0, 0], "id": 1e300}')
        assert json.loads(ws.receive_text())["id"] == 1e300
