"""openapi/asyncapi.json describes WebSocket /v1/stream as the server speaks it: the checked-in file is
what ``python -m service.asyncapi`` generates, its schemas are the OpenAPI components where they share
a name, and a session with a real uvicorn (every client message kind, every answer kind) validates
against its message schemas, both ways."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from jsonschema import Draft202012Validator
from websockets.sync.client import connect

from service.asyncapi import DEFAULT_PATH, document, main, render

from .test_spec_properties import _walk

ROOT = Path(__file__).resolve().parents[2]
FILE = ROOT / "openapi" / "asyncapi.json"
OPENAPI = ROOT / "openapi" / "openapi.json"


@pytest.fixture(scope="module")
def doc() -> dict[str, Any]:
    return json.loads(FILE.read_text())


def test_checked_in_document_is_the_generated_one(tmp_path):
    assert DEFAULT_PATH == FILE
    assert FILE.read_text() == render(document()), "openapi/asyncapi.json is stale: run `make openapi`"
    assert main(["--check"]) == 0
    stale = tmp_path / "asyncapi.json"
    stale.write_text("{}\n")
    assert main(["--check", str(stale)]) == 1


def test_schemas_are_shared_with_the_openapi_components_and_every_ref_resolves(doc):
    openapi = json.loads(OPENAPI.read_text())["components"]["schemas"]
    schemas = doc["components"]["schemas"]
    shared = set(schemas) & set(openapi)
    assert {"FickGaze", "MatrixGaze", "RotationVectorGaze", "InlineEyeModel"} <= shared
    for name in shared:
        assert schemas[name] == openapi[name], name
    for where, node in _walk(doc):
        ref = node.get("$ref")
        if isinstance(ref, str):
            target: Any = doc
            for part in ref.removeprefix("#/").split("/"):
                target = target[part]
            assert isinstance(target, dict), (where, ref)
    channel = doc["channels"]["stream"]
    assert channel["address"] == "/v1/stream"
    op = doc["operations"]["allocate"]
    sent = {m["$ref"].rsplit("/", 1)[1] for m in op["messages"]}
    answered = {m["$ref"].rsplit("/", 1)[1] for m in op["reply"]["messages"]}
    assert sent == {"config", "sample", "block", "reset", "close"}
    assert answered == {"configAck", "sampleResult", "blockResult", "resetAck", "error"}


def _validator(doc, message: str) -> Draft202012Validator:
    payload = doc["components"]["messages"][message]["payload"]
    return Draft202012Validator({**payload, "components": {"schemas": doc["components"]["schemas"]}})


#: The answer's ``type`` → its message in the document.
ANSWERS = {"config": "configAck", "sample": "sampleResult", "block": "blockResult", "reset": "resetAck",
           "error": "error"}


def test_a_real_session_matches_the_documented_messages(doc, live_server):
    session = [
        ("config", {"type": "config", "strategy": "nonnegative_qp", "options": {"upper": {"SO": 1.2}}, "id": "c"}),
        ("sample", {"torque": [1.0, 0.0, 0.0], "gaze": {"horizontal_deg": 10.0, "vertical_deg": 0.0}, "id": 1}),
        ("sample", {"type": "sample", "torque": [0.0, 0.0, 1.0], "gaze": [15.0, -5.0], "id": 2}),
        ("sample", {"torque": [0.0, 0.5, 0.0]}),
        ("block", {"torques": [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0]], "gazes_deg": [[0.0, 0.0], [20.0, 5.0]],
                   "id": {"chunk": 7}}),
        ("block", {"type": "block", "torques": [[200.0, 0.0, 0.0]], "gaze": {"rotation_vector_deg": [0, 0, 10]}}),
        ("config", {"type": "config", "strategy": "pseudo_inverse", "eye": "left", "close_on_error": False}),
        ("block", {"torques": [[1.0, 0.0, 0.0]], "gazes": [None]}),
        # A temporal session: a causal sequence with a rate limit, times from the messages, then dt_s.
        ("config", {"type": "config", "strategy": "nonnegative_qp", "temporal": {"smoothing": 1.0,
                    "rate_limit_N_per_s": {"LR": 50.0}, "activation_ms": "upat"}, "id": "t"}),
        ("sample", {"torque": [0.0, 0.0, -5.0], "time_s": 0.0, "id": "t0"}),
        ("sample", {"torque": [0.0, 0.0, -10.0], "time_s": 0.001}),
        ("block", {"torques": [[0.0, 0.0, -15.0], [0.0, 0.0, -20.0]], "times_s": [0.002, 0.003]}),
        ("reset", {"type": "reset", "id": "r"}),
        ("config", {"type": "config", "dt_s": 0.001}),
        ("block", {"torques": [[2.0, 0.0, 0.0], [4.0, 0.0, 0.0]]}),
        ("reset", {"type": "reset"}),
    ]
    invalid = [
        {"torque": [1.0, 0.0], "id": "short"},          # validation error
        {"torques": [[0.0, 0.0, 0.0]] * 1001},          # a limit of the stream
        {"type": "config", "options": {"nope": 1}},    # an option the strategy does not take
        {"type": "other"},                              # an unknown message type
    ]
    ws_url = live_server.url.replace("http://", "ws://") + "/v1/stream"
    seen: set[str] = set()
    temporal_session = False
    with connect(ws_url, additional_headers=live_server.headers, open_timeout=30) as ws:
        for seq, (kind, msg) in enumerate(session + [("invalid", m) for m in invalid]):
            if kind != "invalid":
                errors = [e.message for e in _validator(doc, kind).iter_errors(msg)]
                assert not errors, (msg, errors)
            ws.send(json.dumps(msg))
            answer = json.loads(ws.recv(timeout=60))
            name = ANSWERS[answer["type"]]
            seen.add(name)
            errors = [f"{'/'.join(map(str, e.absolute_path))}: {e.message}"
                      for e in _validator(doc, name).iter_errors(answer)]
            assert not errors, (msg, answer, errors)
            assert answer["seq"] == seq
            assert (answer["type"] == "error") == (kind == "invalid"), answer
            if kind == "config":
                temporal = "temporal" in msg or "dt_s" in msg
                assert ("temporal" in answer) == temporal, answer
                temporal_session = temporal
            if kind in ("sample", "block"):
                # A temporal session's answers carry the limits and the switches, documented above.
                assert ("limits" in answer and "switched" in answer) == temporal_session, answer
        assert not list(_validator(doc, "close").iter_errors({"type": "close"}))
        ws.send(json.dumps({"type": "close"}))
        with pytest.raises(Exception):
            ws.recv(timeout=30)
        assert ws.close_code == 1000
    assert seen == set(ANSWERS.values())


def test_the_document_refuses_what_the_server_refuses(doc):
    # The client schemas are not looser than the server on the shapes they describe.
    assert list(_validator(doc, "sample").iter_errors({"torque": [1.0, 0.0]}))
    assert list(_validator(doc, "sample").iter_errors({"torque": [1.0, 0.0, 0.0], "gaze": [60.0, 0.0]}))
    assert list(_validator(doc, "block").iter_errors({"torques": [[0.0, 0.0, 0.0]] * 1001}))
    assert list(_validator(doc, "config").iter_errors({"type": "config", "torques": [[0.0, 0.0, 0.0]]}))
