"""openapi/openapi.json is what the app serves; every endpoint documented with examples, stable
operation ids, units and frames on every numeric field. (The response examples are checked against
the app by test_examples_drift.py.)"""

from __future__ import annotations

import json
import re
from pathlib import Path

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
    ("post", "/v1/hold"): "hold",
    ("post", "/v1/allocate/sequence"): "allocate_sequence",
    ("post", "/v1/recording"): "recording",
}
#: A unit (or the word for having none) that every numeric field's description must name.
UNIT = re.compile(r"N·mm|\bmm\b|\bN\b|N²|1/N²|1/\(N·mm\)²|degrees|°|\bms\b|\bs\b|\bg\b|kg·mm²|dimensionless|count|bytes|\bHz\b")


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
