"""Every error class: 422 (schema and library), 413, 401, 404/405, 500 with an error id, 504."""

from __future__ import annotations

import time

import pytest

import allocator
from service import adapter
from service.schemas.errors import ErrorResponse

from .conftest import make_client


def error(r, status):
    assert r.status_code == status, r.text
    body = r.json()
    ErrorResponse.model_validate(body)
    return body


def raw(client, text, path="/v1/allocate"):
    return client.post(path, content=text.encode(), headers={"content-type": "application/json"})


@pytest.mark.parametrize("token", ["NaN", "Infinity", "-Infinity", "1e400"])
def test_nonfinite_json_tokens_are_422_with_field(client, token):
    body = error(raw(client, f'{{"torque": [1, {token}, 0]}}'), 422)
    assert body["detail"][0]["field"] == "torque[1]"
    assert "finite" in body["message"]


def test_nonfinite_in_nested_option_and_gaze(client):
    body = error(raw(client, '{"torque": [1, 0, 0], "options": {"upper": {"SO": NaN}}}'), 422)
    assert body["detail"][0]["field"] == "options.upper.SO"
    body = error(raw(client, '{"torque": [1, 0, 0], "gaze": {"horizontal_deg": Infinity, "vertical_deg": 0}}'), 422)
    assert body["detail"][0]["field"] == "gaze.horizontal_deg"
    body = error(raw(client, '{"torques": [[1, 0, 0], [0, -Infinity, 0]]}', "/v1/allocate/batch"), 422)
    assert body["detail"][0]["field"] == "torques[1][1]"


@pytest.mark.parametrize(
    "body,field,words",
    [
        ({"torque": [1, 0, 0], "options": {"upper": {"XR": 1}}}, "options.upper.XR", "LR, MR"),
        ({"torque": [1, 0, 0], "strategy": "pseudo_inverse", "options": {"muscles_off": ["XX"]}},
         "options.muscles_off[0]", "unknown muscle 'XX'"),
    ],
)
def test_muscle_names_are_checked_against_the_requests_model(client, body, field, words):
    """Not a closed set in the schema (an inline model names its own muscles): the library checks them."""
    out = error(client.post("/v1/allocate", json=body), 422)
    assert out["error"] == "invalid_input"
    d = next(d for d in out["detail"] if d["field"] == field)
    assert d["msg"].startswith(f"{field}: ") and words in d["msg"], d
    assert d["choices"] == ["LR", "MR", "SR", "IR", "SO", "IO"]


@pytest.mark.parametrize(
    ("body", "field", "words"),
    [
        ({"torque": [1, 0]}, "torque", "at least 3"),
        ({"torque": [1, 0, 0, 0]}, "torque", "at most 3"),
        ({"torque": ["1", 0, 0]}, "torque[0]", "must be a number"),
        ({"torque": [True, 0, 0]}, "torque[0]", "must be a number"),
        ({"torque": [1001, 0, 0]}, "torque[0]", "±1000 N·mm"),
        ({"torque": [1, 0, 0], "gaze": {"horizontal_deg": 50.5, "vertical_deg": 0}}, "gaze.horizontal_deg", "±50°"),
        ({"torque": [1, 0, 0], "gaze": {"rotation_vector_deg": [40, 40, 0]}}, "gaze.rotation_vector_deg", "at most 50°"),
        ({"torque": [1, 0, 0], "gaze": {"matrix": [[0, -1, 0], [1, 0, 0], [0, 0, 1]]}}, "gaze.matrix", "at most 50°"),
        ({"torque": [1, 0, 0], "gaze": {"horizontal_deg": 1}}, "gaze.vertical_deg", "is required"),
        ({"torque": [1, 0, 0], "gaze": [1, 2]}, "gaze", "must be an object"),
        ({"torque": [1, 0, 0], "speed": 3}, "speed", "not a known field"),
        ({"torque": [1, 0, 0], "options": {"epsilon": 1}}, "options.epsilon", "not a known field"),
        ({"torque": [1, 0, 0], "strategy": "pseudo_inverse", "options": {"backend": "osqp"}}, "options.backend",
         "not a known field"),
        ({"torque": [1, 0, 0], "strategy": "simplex"}, "strategy", "unknown strategy 'simplex'"),
        ({"torque": [1, 0, 0], "options": {"backend": "gurobi"}}, "options.backend", "must be one of"),
        ({"torque": [1, 0, 0], "options": {"weights": 0}}, "options.weights", "≥ 1e-06"),
        ({"torque": [1, 0, 0], "eye": "both"}, "eye", "must be one of"),
        ({"torque": [1, 0, 0], "model": "nope"}, "model", "must be one of"),
        ({}, "torque", "is required"),
    ],
)
def test_schema_errors_name_the_field_in_a_sentence(client, body, field, words):
    out = error(client.post("/v1/allocate", json=body), 422)
    assert out["error"] == "validation_error"
    fields = [d["field"] for d in out["detail"]]
    assert field in fields, out
    msg = next(d["msg"] for d in out["detail"] if d["field"] == field)
    assert msg.startswith(f"{field}: ") and words in msg, msg


def test_unknown_strategy_lists_choices(client):
    out = error(client.post("/v1/allocate", json={"torque": [1, 0, 0], "strategy": "x"}), 422)
    from allocator.formulations import STRATEGIES

    assert out["detail"][0]["choices"] == list(STRATEGIES)


def test_malformed_and_missing_body(client):
    out = error(raw(client, '{"torque": [1, 0, 0'), 422)
    assert out["detail"][0]["field"] == "body" and "not valid JSON" in out["message"]
    out = error(client.post("/v1/allocate", content=b"\xff\xfe{", headers={"content-type": "application/json"}), 422)
    assert "UTF-8" in out["message"]
    out = error(client.post("/v1/allocate"), 422)
    assert out["message"] == "the request body is required (a JSON object)"
    out = error(client.post("/v1/allocate", json=[1, 2, 3]), 422)
    assert "must be a JSON object" in out["message"]


def test_library_errors_are_422_with_their_message(client):
    out = error(client.post("/v1/allocate", json={"torque": [1, 0, 0], "options": {"lower": 0.5, "upper": 0.1}}), 422)
    assert out["error"] == "invalid_input"
    assert out["detail"][0]["type"] == "OptionError"
    assert out["message"] == "options.lower.LR: lower bound 0.5 N exceeds upper bound 0.1 N"
    out = error(client.post("/v1/allocate", json={"torque": [1, 0, 0], "gaze": {"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 0.9]]}}), 422)
    assert out["detail"][0]["field"] == "gaze.matrix" and "rotation matrix" in out["message"]
    out = error(client.post("/v1/allocate", json={"torque": [1, 0, 0], "strategy": "pseudo_inverse",
                                                   "options": {"A": [{"SR": 1}], "alpha": [0, 1]}}), 422)
    assert out["detail"][0]["field"] == "options.alpha"


def test_library_error_choices_for_a_backend_that_is_not_installed(client, monkeypatch, solves_in_this_process):
    from allocator.formulations import _qp_backends

    only = {"dual_newton": _qp_backends.DualNewton()}
    # Each backend's package is imported when it is first asked for (_backend): only dual_newton imports.
    monkeypatch.setattr(_qp_backends, "_backend", only.get)
    out = error(client.post("/v1/allocate", json={"torque": [1, 0, 0], "options": {"backend": "osqp"}}), 422)
    assert out["detail"][0]["choices"] == ["dual_newton", "active_set"]  # the installed one and its alias
    assert "not installed" in out["message"]


def test_single_gaze_error_in_batch_is_named_gaze(client):
    out = error(client.post("/v1/allocate/batch", json={"torques": [[1, 0, 0]],
                                                         "gaze": {"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 0.9]]}}), 422)
    assert out["detail"][0]["field"] == "gaze.matrix"


def test_batch_gaze_rules(client):
    out = error(client.post("/v1/allocate/batch", json={"torques": [[1, 0, 0]] * 2,
                                                         "gazes": [{"horizontal_deg": 1, "vertical_deg": 0}]}), 422)
    assert out["detail"][0]["field"] == "gazes" and "1 entries for 2 torques" in out["message"]
    out = error(client.post("/v1/allocate/batch", json={"torques": [[1, 0, 0]], "gaze": {"horizontal_deg": 1, "vertical_deg": 0},
                                                         "gazes": [None]}), 422)
    assert "give only one of" in out["message"] and "got gaze, gazes" in out["message"]
    out = error(client.post("/v1/allocate/batch", json={"torques": [[1, 0, 0]], "gazes": [None], "gazes_deg": [[0, 0]]}), 422)
    assert out["detail"][0]["field"] == "gazes_deg" and "got gazes, gazes_deg" in out["message"]
    out = error(client.post("/v1/allocate/batch", json={"torques": [[1, 0, 0]], "gazes_deg": [[0, 51]]}), 422)
    assert out["detail"][0]["field"] == "gazes_deg[0][1]" and "±50°" in out["message"]
    out = error(client.post("/v1/allocate/batch", json={"torques": [[1, 0, 0]], "gazes_deg": [[0, 1, 2]]}), 422)
    assert out["detail"][0]["field"] == "gazes_deg[0]"


def test_batch_limit_is_422_naming_the_setting():
    c = make_client(batch_limit=3)
    ok = c.post("/v1/allocate/batch", json={"torques": [[1, 0, 0]] * 3})
    assert ok.status_code == 200
    out = error(c.post("/v1/allocate/batch", json={"torques": [[1, 0, 0]] * 4}), 422)
    assert out["error"] == "batch_too_large" and "BATCH_LIMIT" in out["message"]


def test_body_over_limit_is_413():
    c = make_client(body_limit_bytes=2048)
    big = {"torques": [[1.0, 0.0, 0.0]] * 200}  # ~3 KB of JSON
    out = error(c.post("/v1/allocate/batch", json=big), 413)
    assert out["error"] == "body_too_large" and "2048" in out["message"]

    def chunks():  # no Content-Length: the limit is enforced while reading
        yield b'{"torques": ['
        for _ in range(300):
            yield b"[1.0, 0.0, 0.0],"
        yield b"[1.0, 0.0, 0.0]]}"

    out = error(c.post("/v1/allocate/batch", content=chunks(), headers={"content-type": "application/json"}), 413)
    assert "more than that" in out["message"]
    assert c.post("/v1/allocate", json={"torque": [1, 0, 0]}).status_code == 200


def test_token_required_on_v1_only_when_set():
    c = make_client(api_token="s3cret")
    assert error(c.post("/v1/allocate", json={"torque": [1, 0, 0]}), 401)["error"] == "unauthorized"
    r = c.get("/v1/strategies", headers={"Authorization": "Bearer wrong"})
    assert error(r, 401)["message"].startswith("this server needs the header")
    assert r.headers["www-authenticate"] == "Bearer"
    assert c.get("/v1/strategies", headers={"Authorization": "Basic czNjcmV0"}).status_code == 401
    assert c.get("/v1/strategies", headers={"Authorization": "Bearer s3cret"}).status_code == 200
    assert c.post("/v1/allocate", json={"torque": [1, 0, 0]}, headers={"Authorization": "Bearer s3cret"}).status_code == 200
    assert c.get("/healthz").status_code == 200
    assert c.get("/readyz").status_code == 200
    assert make_client().get("/v1/strategies").status_code == 200  # no token configured: open


def test_unknown_path_and_method(client):
    assert error(client.get("/v1/nothing"), 404)["error"] == "not_found"
    assert error(client.get("/v1/allocate"), 405)["error"] == "method_not_allowed"


def test_unhandled_error_is_500_with_error_id_and_no_traceback(client, monkeypatch, caplog):
    def boom(*args, **kwargs):
        raise RuntimeError("secret internal detail")

    monkeypatch.setattr(allocator, "allocate", boom)
    with caplog.at_level("ERROR", logger="service.errors"):
        r = client.post("/v1/allocate", json={"torque": [1, 0, 0]})
    out = error(r, 500)
    assert out["error"] == "internal_error" and len(out["error_id"]) == 32
    assert "secret internal detail" not in r.text and "Traceback" not in r.text
    assert out["error_id"] in caplog.text and "secret internal detail" in caplog.text


def test_slow_solve_is_504():
    c = make_client(solve_timeout_s=0.3)
    # min_activation by MILP, 200 rows: seconds of CPU in a solver process, stopped after 0.3 s.
    long = {"torques": [[0.5, 0.0, -0.3]] * 200, "strategy": "min_activation", "options": {"method": "milp"}}
    out = error(c.post("/v1/allocate/batch", json=long), 504)
    assert out["error"] == "solve_timeout" and "SOLVE_TIMEOUT_S" in out["message"]


def test_timeout_raised_inside_a_solve_is_a_500_not_a_504(client, monkeypatch):
    def raises(req, default_model):
        raise TimeoutError("from inside")

    monkeypatch.setattr(adapter, "allocate_one", raises)
    assert error(client.post("/v1/allocate", json={"torque": [1, 0, 0]}), 500)["error"] == "internal_error"
