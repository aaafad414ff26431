"""openapi/openapi.json is what the app serves; every endpoint documented with examples, stable
operation ids, units and frames on every numeric field; the response examples are real outputs."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest

from service import examples
from service.openapi import DEFAULT_PATH, main, render, spec

SPEC_FILE = Path(__file__).resolve().parents[2] / "openapi" / "openapi.json"
OPERATION_IDS = {
    ("post", "/v1/allocate"): "allocate",
    ("post", "/v1/allocate/batch"): "allocate_batch",
    ("post", "/v1/compare"): "compare_strategies",
    ("get", "/v1/strategies"): "list_strategies",
    ("get", "/v1/model"): "get_model",
    ("get", "/healthz"): "healthz",
    ("get", "/readyz"): "readyz",
}
#: A unit (or the word for having none) that every numeric field's description must name.
UNIT = re.compile(r"N·mm|\bmm\b|\bN\b|N²|1/N²|1/\(N·mm\)²|degrees|°|\bms\b|\bs\b|\bg\b|kg·mm²|dimensionless|count|bytes")


def test_checked_in_spec_equals_served_spec(client):
    assert DEFAULT_PATH == SPEC_FILE
    served = client.get("/openapi.json").json()
    assert json.loads(SPEC_FILE.read_text()) == served, "openapi/openapi.json is stale: run `make openapi`"
    assert SPEC_FILE.read_text() == render(spec())
    assert main(["--check"]) == 0


def test_check_mode_detects_a_stale_file(tmp_path):
    stale = tmp_path / "openapi.json"
    stale.write_text("{}\n")
    assert main(["--check", str(stale)]) == 1
    assert main([str(stale)]) == 0 and main(["--check", str(stale)]) == 0


def test_operation_ids_are_stable_and_every_endpoint_has_examples(client):
    doc = client.get("/openapi.json").json()
    found = {(m, p): op["operationId"] for p, ops in doc["paths"].items() for m, op in ops.items()}
    assert found.items() >= OPERATION_IDS.items()  # other routers may add operations; these stay
    assert len(set(found.values())) == len(found)
    for (method, path), op in ((k, doc["paths"][k[1]][k[0]]) for k in found):
        if method == "post":
            assert op["requestBody"]["content"]["application/json"]["examples"], path
        assert op["responses"]["200"]["content"]["application/json"]["examples"], path
        if path.startswith("/v1/"):
            for code in ("401", "422", "500"):
                assert op["responses"][code]["content"]["application/json"]["schema"]["$ref"].endswith("ErrorResponse")


def _numeric_properties(doc):
    """(schema name, property, description) of every property whose values are numbers."""
    schemas = doc["components"]["schemas"]

    def numeric(s):
        if "$ref" in s:
            return False
        if s.get("type") in ("number", "integer"):
            return True
        if s.get("type") == "array":
            return numeric(s.get("items", {}))
        if s.get("type") == "object" and isinstance(s.get("additionalProperties"), dict):
            return numeric(s["additionalProperties"])
        branches = [x for x in s.get("anyOf", []) + s.get("oneOf", []) if x.get("type") != "null"]
        return bool(branches) and all(numeric(x) for x in branches)

    for name, s in schemas.items():
        for prop, ps in s.get("properties", {}).items():
            if numeric(ps):
                yield name, prop, ps.get("description", "")


def test_every_numeric_field_states_its_unit(client):
    doc = client.get("/openapi.json").json()
    props = list(_numeric_properties(doc))
    assert len(props) > 50
    missing = [f"{n}.{p}" for n, p, d in props if not UNIT.search(d)]
    assert not missing, missing


def test_every_vector_field_states_its_frame(client):
    doc = client.get("/openapi.json").json()
    for name, prop, desc in _numeric_properties(doc):
        if "[x, y, z]" in desc:
            assert "head frame" in desc, f"{name}.{prop}"


def _close(a, b, path="$"):
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), f"{path}: keys {sorted(a)} vs {sorted(b)}"
        for k in a:
            if k in ("solve_time_ms",):
                continue
            _close(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _close(x, y, f"{path}[{i}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert math.isclose(a, b, rel_tol=2e-5, abs_tol=1e-6), f"{path}: {a} vs {b}"
    else:
        assert a == b, f"{path}: {a!r} vs {b!r}"


@pytest.mark.parametrize(
    ("name", "path", "requests"),
    [("allocate", "/v1/allocate", examples.ALLOCATE), ("batch", "/v1/allocate/batch", examples.BATCH),
     ("compare", "/v1/compare", examples.COMPARE)],
)
def test_response_examples_are_what_the_app_returns(client, name, path, requests):
    documented = examples.response_examples(name)
    assert set(documented) == set(requests)
    for key, ex in requests.items():
        r = client.post(path, json=ex["value"])
        assert r.status_code == 200, r.text
        _close(documented[key]["value"], r.json(), f"{name}.{key}")


def test_model_and_strategies_examples_are_what_the_app_returns(client):
    got = client.get("/v1/model", params=examples.MODEL_QUERY).json()
    ex = examples.response_examples("model")["gaze_10_deg_adduction"]["value"]
    got["sources"] = {k: got["sources"][k] for k in ex["sources"]}  # the example keeps two sources
    _close(ex, got, "model")
    _close(examples.response_examples("strategies")["strategies"]["value"], client.get("/v1/strategies").json())
    _close(examples.response_examples("health")["ok"]["value"], client.get("/healthz").json())
    _close(examples.response_examples("ready")["ready"]["value"], client.get("/readyz").json())
