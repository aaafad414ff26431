"""A catalogue of bad requests across the endpoints, each → its documented 4xx with a message that
names the problem, run in-process (TestClient) and against a real uvicorn on 127.0.0.1.

Each case states the status, the error kind, the field the message must name (``None`` when the
problem is the whole body or request) and words the message must contain. Every response must be
the shared error body, with no traceback or internal path. After the whole catalogue, the server
still answers /healthz and a valid request correctly.
"""

from __future__ import annotations

import copy
import json
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import httpx
import pytest

from allocator import EyeModel, allocate
from service.schemas.errors import ErrorResponse

from .conftest import ROOT, TOKEN, make_client, start_live_server

BATCH_LIMIT = 50
BODY_LIMIT = 16 * 1024
#: A small cost budget, so that the catalogue can reach it with small bodies.
COST_BUDGET = 1.0
SETTINGS = {"batch_limit": BATCH_LIMIT, "body_limit_bytes": BODY_LIMIT, "api_token": TOKEN, "cost_budget_s": COST_BUDGET}
AUTH = {"Authorization": f"Bearer {TOKEN}"}
SPEC = json.loads((ROOT / "openapi" / "openapi.json").read_text())
#: What must never appear in a response: a traceback, a source file, a path on the server.
LEAK = re.compile(r"Traceback|File \"|\.py\b|/work/|/usr/|site-packages|\.venv")

_UNSET: Any = object()


@dataclass(frozen=True)
class Bad:
    """One bad request and what the answer must say."""

    id: str
    path: str
    status: int
    error: str
    field: str | None
    words: tuple[str, ...]
    json: Any = _UNSET
    raw: bytes | Callable[[], Iterator[bytes]] | None = None
    method: str = "POST"
    headers: dict[str, str] = field(default_factory=dict)
    auth: bool = True
    params: dict[str, str] | None = None


def J(id, path, body, status, error, fld, *words, **kw) -> Bad:  # noqa: N802 - a table row
    return Bad(id, path, status, error, fld, words, json=body, **kw)


def R(id, path, text, status, error, fld, *words, **kw) -> Bad:  # noqa: N802
    raw = text.encode() if isinstance(text, str) else text
    return Bad(id, path, status, error, fld, words, raw=raw, headers={"content-type": "application/json"}, **kw)


def _model(**changes: Any) -> dict[str, Any]:
    """The default geometry as an inline model (named 'custom'), with muscle changes {name: {key: value}}."""
    d = EyeModel.default().to_dict()
    d["name"] = "custom"
    d.pop("sources")
    for m in d["muscles"]:
        m.update(changes.get(m["name"], {}))
    return d


def _big_model(n: int) -> dict[str, Any]:
    """An inline model of ``n`` actuators M0…, copies of the default's six muscles (valid geometry)."""
    d = _model()
    base = d["muscles"]
    d.update(name="many_actuators", muscle_set="custom",
             muscles=[{**copy.deepcopy(base[i % 6]), "name": f"M{i}"} for i in range(n)])
    return d


LR_ORIGIN = EyeModel.default().origin[0].tolist()
T = [1.0, 0.0, 0.0]
A, B, C, H, M = "/v1/allocate", "/v1/allocate/batch", "/v1/compare", "/v1/hold", "/v1/model"
V, VE, IN = "validation_error", "invalid_input", "invalid_input"
NONFINITE = "must be a finite number"


def _chunks() -> Iterator[bytes]:
    # A body without Content-Length, larger than BODY_LIMIT: refused while it is read.
    yield b'{"torques": ['
    for _ in range(BODY_LIMIT // 16 + 10):
        yield b"[1.0, 0.0, 0.0],"
    yield b"[1.0, 0.0, 0.0]]}"


CASES: list[Bad] = [
    # --- non-finite numbers: JSON tokens, strings, overflow, huge
    R("nan_token", A, '{"torque": [NaN, 0, 0]}', 422, V, "torque[0]", NONFINITE),
    R("infinity_token", A, '{"torque": [1, Infinity, 0]}', 422, V, "torque[1]", NONFINITE),
    R("minus_infinity_token", A, '{"torque": [1, 0, -Infinity]}', 422, V, "torque[2]", NONFINITE),
    R("overflow_1e400", A, '{"torque": [1e400, 0, 0]}', 422, V, "torque[0]", NONFINITE),
    J("nan_string", A, {"torque": ["NaN", 0, 0]}, 422, V, "torque[0]", "must be a number", "'NaN'"),
    J("infinity_string", A, {"torque": [1, "Infinity", 0]}, 422, V, "torque[1]", "must be a number", "'Infinity'"),
    J("huge_1e308_torque", A, {"torque": [1e308, 0, 0]}, 422, V, "torque[0]", "±1000 N·mm"),
    J("huge_1e308_option", A, {"torque": T, "options": {"upper": 1e308}}, 422, V, "options.upper", "≤ 100"),
    R("nan_in_option", A, '{"torque": [1, 0, 0], "options": {"weights": {"SO": NaN}}}', 422, V, "options.weights.SO",
      NONFINITE),
    R("nan_in_gaze", H, '{"gaze": {"horizontal_deg": NaN, "vertical_deg": 0}}', 422, V, "gaze.horizontal_deg",
      NONFINITE),
    # --- shapes and types
    J("torque_too_short", A, {"torque": [1, 0]}, 422, V, "torque", "at least 3", "[x, y, z]"),
    J("torque_too_long", A, {"torque": [1, 0, 0, 0]}, 422, V, "torque", "at most 3"),
    J("nested_array", A, {"torque": [[1, 0, 0]]}, 422, V, "torque[0]", "must be a number"),
    J("torque_null", A, {"torque": None}, 422, V, "torque", "must be an array"),
    J("component_null", A, {"torque": [None, 0, 0]}, 422, V, "torque[0]", "must be a number", "None"),
    J("boolean_component", A, {"torque": [True, 0, 0]}, 422, V, "torque[0]", "must be a number", "True"),
    J("torque_as_string", A, {"torque": "1, 0, 0"}, 422, V, "torque", "must be an array"),
    J("torque_as_object", A, {"torque": {"x": 1}}, 422, V, "torque", "must be an array"),
    J("missing_torque", A, {}, 422, V, "torque", "is required"),
    J("unknown_field", A, {"torque": T, "torq": [1, 0, 0]}, 422, V, "torq", "not a known field"),
    J("boolean_option", A, {"torque": T, "strategy": "pseudo_inverse", "options": {"redistribute": "yes"}}, 422, V,
      "options.redistribute", "true or false"),
    # --- gaze
    J("gaze_out_of_range", A, {"torque": T, "gaze": {"horizontal_deg": 51, "vertical_deg": 0}}, 422, V,
      "gaze.horizontal_deg", "±50°"),
    J("gaze_rotation_too_large", A, {"torque": T, "gaze": {"rotation_vector_deg": [40, 40, 0]}}, 422, V,
      "gaze.rotation_vector_deg", "at most 50°"),
    J("gaze_not_a_rotation", A, {"torque": T, "gaze": {"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 0.9]]}}, 422, IN,
      "gaze.matrix", "rotation matrix"),
    J("gaze_half_given", A, {"torque": T, "gaze": {"horizontal_deg": 1}}, 422, V, "gaze.vertical_deg", "is required"),
    J("gaze_wrong_type", A, {"torque": T, "gaze": [10, 0]}, 422, V, "gaze", "must be an object"),
    # --- bounds and options
    J("negative_lower_bound", A, {"torque": T, "options": {"lower": -0.1}}, 422, V, "options.lower", "≥ 0"),
    J("negative_upper_bound", A, {"torque": T, "options": {"upper": {"SR": -1}}}, 422, V, "options.upper.SR", "≥ 0"),
    J("inverted_bounds", A, {"torque": T, "options": {"lower": 1.0, "upper": 0.5}}, 422, IN, "options.lower.LR",
      "exceeds upper bound"),
    J("zero_tolerance", A, {"torque": T, "options": {"tolerance": 0}}, 422, V, "options.tolerance", "≥ 1e-12"),
    J("unknown_strategy", A, {"torque": T, "strategy": "simplex"}, 422, V, "strategy", "unknown strategy 'simplex'",
      "nonnegative_qp"),
    J("unknown_backend", A, {"torque": T, "options": {"backend": "gurobi"}}, 422, V, "options.backend",
      "must be one of", "'osqp'"),
    J("unknown_group", A, {"torque": T, "strategy": "pseudo_inverse", "options": {"group": "convergence"}}, 422, V,
      "options.group", "must be one of", "'elevation'"),
    # Muscle names are checked against the request's own model by the library (an inline model may name
    # its muscles M0…), so these are the library's invalid_input, listing that model's muscles.
    J("unknown_muscle_in_bounds", A, {"torque": T, "options": {"upper": {"XR": 1}}}, 422, IN, "options.upper.XR",
      "unknown muscle 'XR'", "LR, MR, SR, IR, SO, IO"),
    J("unknown_muscle_switched_off", A, {"torque": T, "strategy": "pseudo_inverse", "options": {"muscles_off": ["XR"]}},
      422, IN, "options.muscles_off[0]", "unknown muscle 'XR'"),
    J("option_of_another_strategy", A, {"torque": T, "options": {"epsilon": 0.1}}, 422, V, "options.epsilon",
      "not a known field"),
    J("qp_option_on_pseudo_inverse", A, {"torque": T, "strategy": "pseudo_inverse", "options": {"backend": "osqp"}},
      422, V, "options.backend", "not a known field"),
    J("A_rows_as_lists", A, {"torque": T, "strategy": "pseudo_inverse", "options": {"A": [[1, 0, 0, 0, 0, 0]]}}, 422,
      V, "options.A[0]", "must be a JSON object"),
    J("A_too_many_rows", A, {"torque": T, "strategy": "pseudo_inverse", "options": {"A": [{"LR": 1}] * 7}}, 422, IN,
      "options.A", "at most 6 (one per muscle)"),
    J("A_alpha_mismatch", A, {"torque": T, "strategy": "pseudo_inverse", "options": {"A": [{"SR": 1}], "alpha": [0, 1]}},
      422, IN, "options.alpha", "alpha"),
    # Contradictory constraint rows (LR = 0 and LR = 1): no force satisfies them (was 200 with LR = 0.5).
    J("A_rows_inconsistent", A, {"torque": T, "strategy": "pseudo_inverse",
                                 "options": {"A": [{"LR": 1}, {"LR": 1}], "alpha": [0, 1]}},
      422, IN, "options.A", "inconsistent", "row 1"),
    J("A_row_on_a_switched_off_muscle", B, {"torques": [T], "strategy": "pseudo_inverse",
                                            "options": {"A": [{"IR": 1}], "alpha": [0.2], "group": "elevation"}},
      422, IN, "options.A", "inconsistent", "switched off"),
    J("unknown_eye", A, {"torque": T, "eye": "both"}, 422, V, "eye", "must be one of"),
    J("unknown_model", A, {"torque": T, "model": "listing"}, 422, V, "model", "must be one of", "'miller_demer'"),
    J("model_wrong_type", A, {"torque": T, "model": 3}, 422, V, "model", "bundled model name", "eye-model object"),
    # --- custom geometry (inline model)
    J("pulley_inside_globe", A, {"torque": T, "model": _model(LR={"pulley_mm": [3.0, 2.0, 1.0]})}, 422, IN,
      "model.muscles.LR.pulley_mm", "inside the globe"),
    J("pulley_coincides_with_origin", A, {"torque": T, "model": _model(LR={"pulley_mm": LR_ORIGIN})}, 422, IN,
      "model.muscles.LR.pulley_mm", "coincides with the origin"),
    J("insertion_inside_globe", A, {"torque": T, "model": _model(SR={"insertion_mm": [0.0, 2.0, 3.0]})}, 422, IN,
      "model.muscles.SR.insertion_mm", "inside the globe"),
    J("model_missing_muscle", B, {"torques": [T], "model": {**_model(), "muscles": _model()["muscles"][:5]}}, 422, IN,
      "model.muscles.IO", "missing muscle"),
    J("model_coordinate_1e308", C, {"torques": [T], "model": _model(LR={"origin_mm": [1e308, 0, 0]})}, 422, V,
      "model.muscles[0].origin_mm[0]", "≤ 200"),
    J("model_named_like_a_bundled_one", A, {"torque": T, "model": {**_model(), "name": "miller_demer"}}, 422, V,
      "model.name", "bundled model"),
    J("model_unknown_field", H, {"gaze": {"horizontal_deg": 5, "vertical_deg": 0}, "model": {**_model(), "color": 1}},
      422, V, "model.color", "not a known field"),
    # --- batches
    J("empty_batch", B, {"torques": []}, 422, V, "torques", "at least 1 item"),
    J("ragged_batch", B, {"torques": [[1, 0, 0], [1, 0]]}, 422, V, "torques[1]", "at least 3"),
    J("batch_over_limit", B, {"torques": [T] * (BATCH_LIMIT + 1)}, 422, "batch_too_large", "torques",
      f"at most {BATCH_LIMIT}", "BATCH_LIMIT"),
    J("batch_gaze_count", B, {"torques": [T, T], "gazes_deg": [[0, 0]]}, 422, V, "gazes_deg", "1 entries for 2"),
    J("batch_gaze_out_of_range", B, {"torques": [T], "gazes_deg": [[0, 60]]}, 422, V, "gazes_deg[0][1]", "±50°"),
    J("compare_too_many_torques", C, {"torques": [T] * 17}, 422, V, "torques", "at most 16"),
    J("compare_unknown_strategy", C, {"torques": [T], "strategies": [{"strategy": "greedy"}]}, 422, V,
      "strategies[0].strategy", "unknown strategy 'greedy'"),
    # --- cheap limits before expensive ones, and the cost budget (issue 13)
    J("batch_over_limit_of_invalid_rows", B, {"torques": [["a", "b", "c"]] * (BATCH_LIMIT + 1)}, 422,
      "batch_too_large", "torques", f"at most {BATCH_LIMIT}", "BATCH_LIMIT"),
    J("milp_batch_over_cost_budget", B, {"torques": [T] * 40, "strategy": "min_activation",
                                         "options": {"method": "milp"}}, 422, "over_cost_budget", "body",
      "COST_BUDGET_S", f"at most {COST_BUDGET:g} s", "send at most"),
    J("cvxpy_batch_on_a_12_muscle_model_over_cost_budget", B, {"torques": [T] * 50, "options": {"backend": "cvxpy"},
                                                               "model": _big_model(12)}, 422, "over_cost_budget",
      "body", "COST_BUDGET_S", "12-muscle"),
    J("compare_multiplies_the_cost", C, {"torques": [T] * 16, "strategies": [
        {"strategy": "min_activation", "options": {"method": "milp"}}] * 3}, 422, "over_cost_budget", "body",
      "COST_BUDGET_S"),
    J("min_activation_on_a_big_custom_model_over_budget", A, {"torque": T, "strategy": "min_activation",
                                                              "model": _big_model(16)}, 422, "over_cost_budget",
      "body", "16-muscle", "another method, criterion or strategy"),
    J("invalid_body_over_budget_is_refused_first", B, {"torques": [T] * 40, "strategy": "min_activation",
                                                       "options": {"method": "milp", "colour": 1}}, 422,
      "over_cost_budget", "body", "COST_BUDGET_S"),
    R("integer_of_5000_digits", A, '{"torque": [1' + "0" * 5000 + ', 0, 0]}', 422, V, "body", "out of range",
      "4300 digits"),
    Bad("bad_json_without_content_type", A, 422, V, "body", ("not valid JSON",), raw=b'{"torque": [1, 0'),
    R("bad_json_without_token", A, '{"torque": [1, 0', 401, "unauthorized", None, "Authorization: Bearer",
      auth=False),
    J("over_size_body_without_token", B, {"torques": [T] * (BODY_LIMIT // 10)}, 401, "unauthorized", None,
      "missing or wrong", auth=False),
    J("invalid_batch_without_token", B, {"torques": [["a"]] * 10}, 401, "unauthorized", None, "Authorization",
      auth=False, headers={"Authorization": "Basic dXNlcjpwYXNz"}),
    J("hold_missing_gaze", H, {}, 422, V, "gaze", "is required"),
    J("hold_tonic_activation_at_one", H, {"gaze": {"horizontal_deg": 5, "vertical_deg": 0},
      "physiology": {"tonic_activation": 1.0}}, 422, V, "physiology.tonic_activation", "must be < 1"),
    J("hold_tonic_activation_unknown_preset", H, {"gaze": {"horizontal_deg": 5, "vertical_deg": 0},
      "physiology": {"tonic_activation": "high"}}, 422, V, "physiology.tonic_activation", "must be a number"),
    J("hold_physiology_wrong_type", H, {"gaze": {"horizontal_deg": 5, "vertical_deg": 0}, "physiology": "yes"}, 422,
      V, "physiology", "must be true, false"),
    # --- the body itself
    J("body_over_size_limit", B, {"torques": [T] * (BODY_LIMIT // 10)}, 413, "body_too_large", None,
      f"at most {BODY_LIMIT} bytes", "BODY_LIMIT_BYTES"),
    Bad("chunked_body_over_size_limit", B, 413, "body_too_large", None, (f"at most {BODY_LIMIT} bytes",), raw=_chunks,
        headers={"content-type": "application/json"}),
    R("deeply_nested_json", A, '{"torque": ' + "[" * 3000 + "]" * 3000 + "}", 422, V, "body", "too deeply"),
    R("nested_beyond_the_schema", A, '{"torque": ' + "[" * 200 + "]" * 200 + "}", 422, V, "torque[0]",
      "must be a number"),
    R("invalid_json", A, '{"torque": [1, 0, 0', 422, V, "body", "not valid JSON"),
    R("not_utf8", A, b'{"torque": [1, 0, 0], "eye": "\xff"}', 422, V, "body", "UTF-8"),
    R("json_array_body", A, "[1, 0, 0]", 422, V, "body", "must be a JSON object"),
    R("empty_body", A, "", 422, V, "body", "request body is required"),
    Bad("wrong_content_type", A, 415, "unsupported_media_type", None, ("text/plain", "Content-Type: application/json"),
        raw=b'{"torque": [1, 0, 0]}', headers={"content-type": "text/plain"}),
    Bad("form_encoded", A, 415, "unsupported_media_type", None, ("application/x-www-form-urlencoded",),
        raw=b"torque=1,0,0", headers={"content-type": "application/x-www-form-urlencoded"}),
    # --- authentication, routing, query strings
    J("missing_token", A, {"torque": T}, 401, "unauthorized", None, "Authorization: Bearer", auth=False),
    J("wrong_token", A, {"torque": T}, 401, "unauthorized", None, "missing or wrong", auth=False,
      headers={"Authorization": "Bearer " + TOKEN[:-1]}),
    Bad("unknown_path", "/v1/allocate/many", 404, "not_found", None, ("no such endpoint",), json={"torques": [T]}),
    Bad("wrong_method", A, 405, "method_not_allowed", None, ("Method Not Allowed",), method="GET"),
    Bad("query_nan", M, 422, V, "horizontal_deg", ("finite",), method="GET", params={"horizontal_deg": "NaN"}),
    Bad("query_out_of_range", M, 422, V, "vertical_deg", ("±50°",), method="GET", params={"vertical_deg": "-60"}),
    Bad("query_not_a_number", M, 422, V, "horizontal_deg", ("must be a number",), method="GET",
        params={"horizontal_deg": "ten"}),
    Bad("query_unknown_parameter", M, 422, V, "gaze", ("not a known field",), method="GET", params={"gaze": "1"}),
    Bad("query_unknown_model", M, 422, V, "model", ("must be one of",), method="GET", params={"model": "x"}),
]
assert len({c.id for c in CASES}) == len(CASES)


def send(client: httpx.Client, case: Bad) -> httpx.Response:
    headers = {**(AUTH if case.auth else {}), **case.headers}
    kw: dict[str, Any] = {"headers": headers, "params": case.params}
    if case.json is not _UNSET:
        kw["json"] = case.json
    elif case.raw is not None:
        kw["content"] = case.raw() if callable(case.raw) else case.raw
    return client.request(case.method, case.path, **kw)


def check(r: httpx.Response, case: Bad) -> None:
    assert r.status_code == case.status, f"{case.id}: {r.status_code} {r.text[:500]}"
    assert r.headers["content-type"].startswith("application/json"), case.id
    assert not LEAK.search(r.text), f"{case.id} leaks internals: {r.text[:500]}"
    body = r.json()
    ErrorResponse.model_validate(body)
    assert body["error"] == case.error, (case.id, body)
    if case.field is None:
        text = body["message"]
    else:
        found = {d["field"]: d["msg"] for d in body["detail"]}
        assert case.field in found, (case.id, body)
        text = found[case.field]
        if case.field != "body":  # sentences about the whole body do not start with a field path
            assert text.startswith(f"{case.field}: "), (case.id, text)
        assert body["message"].startswith(body["detail"][0]["msg"]), (case.id, body)
    for w in case.words:
        if w:
            assert w in text, f"{case.id}: {w!r} not in {text!r}"
    # The status is documented for the operation (404 and 405 are for paths/methods the spec lacks).
    op = SPEC["paths"].get(case.path, {}).get(case.method.lower())
    if op is not None:
        assert str(case.status) in op["responses"], f"{case.id}: {case.status} not documented for {case.path}"


def check_still_serving(client: httpx.Client) -> None:
    assert client.get("/healthz").json() == {"status": "ok"}
    r = client.post(A, json={"torque": [1.0, 0.0, 0.5], "gaze": {"horizontal_deg": 10, "vertical_deg": 5}},
                    headers=AUTH)
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["status"] == "optimal" and body["residual_norm"] < 1e-9
    assert body["produced_torque"] == pytest.approx([1.0, 0.0, 0.5], abs=1e-9)
    assert min(body["forces"].values()) >= 0.0
    r = client.post(A, json={"torque": T, "model": _model()}, headers=AUTH)  # the inline form of the default model
    assert r.status_code == 200 and r.json()["model"] == "custom", r.text
    assert r.json()["forces"] == pytest.approx(client.post(A, json={"torque": T}, headers=AUTH).json()["forces"])


@pytest.fixture(scope="module")
def in_process():
    with make_client(**SETTINGS) as c:
        yield c


@pytest.fixture(scope="module")
def over_http(tmp_path_factory):
    server = start_live_server(tmp_path_factory.mktemp("bad"), BATCH_LIMIT=str(BATCH_LIMIT),
                               BODY_LIMIT_BYTES=str(BODY_LIMIT), COST_BUDGET_S=str(COST_BUDGET))
    with httpx.Client(base_url=server.url, timeout=30.0) as c:
        yield c
    assert server.stop() == 0
    assert "Traceback" not in server.log(), server.log()


def test_catalogue_is_large_and_covers_every_post_endpoint():
    assert len(CASES) >= 25
    assert {c.path for c in CASES} >= {A, B, C, H, M}


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_request_in_process(in_process, case):
    check(send(in_process, case), case)


def test_in_process_server_still_serves_after_the_catalogue(in_process):
    for case in CASES:
        check(send(in_process, case), case)
    check_still_serving(in_process)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_request_over_http(over_http, case):
    check(send(over_http, case), case)


def test_uvicorn_still_serves_after_the_catalogue(over_http):
    for case in CASES:
        check(send(over_http, case), case)
    check_still_serving(over_http)


def test_inline_model_is_validated_by_the_library_and_used():
    """The inline model is the library's: the default geometry sent inline gives the default's
    answer, a changed point changes G, and a custom actuator set works with every strategy."""
    c = make_client()
    shifted = _model(SO={"insertion_mm": [2.0, -8.5, 8.6]})
    ref = c.post(A, json={"torque": [0, 0, 1]}).json()
    moved = c.post(A, json={"torque": [0, 0, 1], "model": shifted}).json()
    assert moved["status"] == "optimal" and moved["forces"] != pytest.approx(ref["forces"])
    expected = EyeModel.from_dict({**shifted, "name": "x"}).moment_matrix()
    F = [moved["forces"][m] for m in moved["muscles"]]
    assert (expected @ F).tolist() == pytest.approx([0, 0, 1], abs=1e-9)
    four = copy.deepcopy(_model())
    four.update(name="four_actuators", muscle_set="custom", muscles=four["muscles"][:4])
    for i, m in enumerate(four["muscles"]):
        m["name"] = f"M{i}"
    for strategy in ("nonnegative_qp", "min_activation", "pseudo_inverse"):
        r = c.post(A, json={"torque": [0.5, 0, 0], "model": four, "strategy": strategy})
        assert r.status_code == 200, r.text
        assert r.json()["muscles"] == ["M0", "M1", "M2", "M3"] and r.json()["model"] == "four_actuators"
    left = c.post(A, json={"torque": [0, 0, 1], "model": _model(), "eye": "left"}).json()
    assert left["eye"] == "left" and left["status"] == "optimal"


@pytest.mark.parametrize("transport", ["in_process", "over_http"])
def test_per_muscle_options_name_the_inline_models_muscles(transport, request):
    """Options address a custom model's own muscles by name (issue 13): per-muscle bounds, muscles_off
    beyond six names and constraint rows; a name the model lacks is a 422 naming the option and listing
    that model's muscles."""
    c = request.getfixturevalue(transport)
    eight = _big_model(8)
    names = [m["name"] for m in eight["muscles"]]
    r = c.post(A, headers=AUTH, json={"torque": [0.3, 0, 0], "model": eight, "options": {"upper": {"M0": 0.2, "M7": 0.5}}})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["muscles"] == names and body["tensions"]["M0"] <= 0.2 + 1e-9
    lib = allocate([0.3, 0, 0], model=EyeModel.from_dict(eight), upper={"M0": 0.2, "M7": 0.5})
    assert [body["forces"][m] for m in names] == pytest.approx(lib.forces.tolist(), abs=1e-12)
    off = names[:7]  # more than six names
    r = c.post(A, headers=AUTH, json={"torque": [0, 0, 0], "model": eight, "strategy": "pseudo_inverse",
                        "options": {"muscles_off": off, "A": [{"M7": 1.0}], "alpha": [0.0]}})
    assert r.status_code == 200, r.text
    assert all(abs(r.json()["forces"][m]) < 1e-12 for m in names)
    r = c.post(A, headers=AUTH, json={"torque": [0.3, 0, 0], "model": eight, "options": {"upper": {"LR": 0.2}}})
    assert r.status_code == 422, r.text
    err = r.json()
    assert "options.upper" in err["message"] and "LR" in err["message"]
    assert err["detail"][0]["choices"] == names
    # The bundled model still names its own six, with the same error for anything else.
    r = c.post(A, headers=AUTH, json={"torque": [0.3, 0, 0], "options": {"upper": {"M0": 0.2}}})
    assert r.status_code == 422 and r.json()["detail"][0]["choices"] == ["LR", "MR", "SR", "IR", "SO", "IO"], r.text
