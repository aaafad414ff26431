"""Properties of the published spec that generated clients rely on, checked over every schema and
every operation (so that endpoints added later are held to them too): unique schema names and titles,
examples that validate against their own schemas (nulls included), closed maps, discriminated unions,
the optional-token security rule, servers, enums for statuses and error kinds."""

from __future__ import annotations

import itertools
import re
from pathlib import Path
from typing import Any

import pytest
from jsonschema import Draft202012Validator

from service import errors as service_errors
from service.schemas.errors import ERROR_KINDS

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def doc(client) -> dict[str, Any]:
    return client.get("/openapi.json").json()


def _walk(node: Any, path: str = "#"):
    """Every (JSON pointer, dict) in ``node``, depth first."""
    if isinstance(node, dict):
        yield path, node
        for k, v in node.items():
            yield from _walk(v, f"{path}/{k}")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _walk(v, f"{path}/{i}")


def _schemas(doc):
    """(pointer, schema) of every schema object: components and the operations' inline ones."""
    for name, s in doc["components"]["schemas"].items():
        yield from _walk(s, f"#/components/schemas/{name}")
    for path, ops in doc["paths"].items():
        for method, op in ops.items():
            for media in op.get("requestBody", {}).get("content", {}).values():
                yield from _walk(media["schema"], f"{method} {path} body")
            for code, r in op.get("responses", {}).items():
                for media in r.get("content", {}).values():
                    if "schema" in media:
                        yield from _walk(media["schema"], f"{method} {path} {code}")


def _resolve(doc, s):
    while "$ref" in s:
        s = doc["components"]["schemas"][s["$ref"].rsplit("/", 1)[1]]
    return s


def _operations(doc):
    for path, ops in doc["paths"].items():
        for method, op in ops.items():
            yield method, path, op


def test_every_schema_has_a_unique_name_and_its_title(doc):
    schemas = doc["components"]["schemas"]
    # pydantic names a clash module__Class__1; a generator then sees two schemas with one title.
    clashes = [n for n in schemas if "__" in n]
    assert not clashes, f"schema names from a clash of model names: {clashes}"
    titles = [s.get("title") for s in schemas.values()]
    assert all(titles), [n for n, s in schemas.items() if not s.get("title")]
    dup = sorted(t for t in set(titles) if titles.count(t) > 1)
    assert not dup, f"titles used by more than one schema: {dup}"
    for name, s in schemas.items():
        assert s["title"] == name, (name, s["title"])


def _validator(doc, schema):
    # "#/components/…" refs resolve against the root: the schema with the document's components.
    return Draft202012Validator({**schema, "components": doc["components"]})


def _examples(doc):
    """(where, schema, value) of every request and response example of every operation."""
    for method, path, op in _operations(doc):
        for media in op.get("requestBody", {}).get("content", {}).values():
            for key, ex in media.get("examples", {}).items():
                yield f"{method} {path} body {key}", media["schema"], ex["value"]
        for code, r in op.get("responses", {}).items():
            for media in r.get("content", {}).values():
                for key, ex in media.get("examples", {}).items():
                    yield f"{method} {path} {code} {key}", media["schema"], ex["value"]


def test_every_example_validates_against_its_own_schema(doc):
    found = list(_examples(doc))
    assert len(found) >= 20  # every endpoint has request and response examples
    problems = []
    for where, schema, value in found:
        for e in _validator(doc, schema).iter_errors(value):
            problems.append(f"{where}: {'/'.join(map(str, e.absolute_path))}: {e.message}")
    assert not problems, "\n".join(problems[:20])


def test_examples_keep_their_null_fields(doc):
    # FastAPI's generator drops nulls everywhere; the spec must carry what the server sends.
    value = doc["paths"]["/v1/allocate"]["post"]["responses"]["200"]["content"]["application/json"][
        "examples"]["elevation"]["value"]
    assert "gaze" in value and value["gaze"] is None
    nulls = [w for w, _, v in _examples(doc) for _p, node in _walk(v) if None in node.values()]
    assert len(nulls) >= 5


def test_no_schema_leaves_an_object_open(doc):
    """Every map types its values (``additionalProperties: <schema>``, keys by ``propertyNames``), and no
    object accepts untyped extra members: generated clients otherwise type the values ``unknown``, or
    (``patternProperties`` with ``additionalProperties: false``) drop every key."""
    problems = []
    for where, s in _schemas(doc):
        if "patternProperties" in s:
            problems.append(f"{where}: patternProperties (use additionalProperties + propertyNames)")
        if s.get("additionalProperties") in (True, {}):
            problems.append(f"{where}: additionalProperties {s['additionalProperties']!r}")
        if s.get("type") == "object" and not ({"properties", "additionalProperties", "patternProperties"} & set(s)):
            problems.append(f"{where}: an object with no properties")
    assert not problems, "\n".join(problems)


def test_every_union_of_objects_is_discriminated_or_exclusive(doc):
    """A oneOf/anyOf over object schemas either has a discriminator (property required in every
    member, with one constant value each, and a mapping covering every member) or members that no
    value can match together (each requires a property that the others do not allow)."""
    for where, s in _schemas(doc):
        for key in ("oneOf", "anyOf"):
            members = [m for m in s.get(key, []) if "$ref" in m]
            if len(members) < 2:
                continue
            resolved = {m["$ref"]: _resolve(doc, m) for m in members}
            if "discriminator" in s:
                d = s["discriminator"]
                assert set(d["mapping"].values()) == set(resolved), where
                for value, ref in d["mapping"].items():
                    member = resolved[ref]
                    assert d["propertyName"] in member.get("required", []), (where, ref)
                    assert member["properties"][d["propertyName"]].get("const") == value, (where, ref)
                continue
            for (ra, a), (rb, b) in itertools.permutations(resolved.items(), 2):
                assert a.get("additionalProperties") is False, (where, ra)
                assert set(a.get("required", [])) - set(b.get("properties", {})), (
                    f"{where}: {ra} and {rb} overlap (add a discriminator)")


def test_strategy_unions_name_every_strategy(doc, client):
    """Each union over ``strategy`` names every strategy its endpoint serves: all of them, except
    /v1/allocate/sequence (and the stream's temporal sessions), which serve the strategies with a
    temporal form (allocator.temporal.sequence_strategies())."""
    from allocator.temporal import sequence_strategies

    SEQUENCE_STRATEGIES = sequence_strategies()

    names = {s["name"] for s in client.get("/v1/strategies").json()["strategies"]}
    unions = [s for _w, s in _schemas(doc) if s.get("discriminator", {}).get("propertyName") == "strategy"]
    assert len(unions) >= 6  # allocate, batch, hold, compare entries, sequence, recording
    sequence = doc["paths"]["/v1/allocate/sequence"]["post"]["requestBody"]["content"]["application/json"]["schema"]
    assert set(sequence["discriminator"]["mapping"]) == names & set(SEQUENCE_STRATEGIES)
    for u in unions:
        refs = set(u["discriminator"]["mapping"].values())
        expected = names & set(SEQUENCE_STRATEGIES) if all(r.endswith("Sequence") for r in refs) else names
        assert set(u["discriminator"]["mapping"]) == expected, refs


@pytest.mark.parametrize("path, body", [
    ("/v1/allocate", {"torque": [1.0, 0.0, 0.5]}),
    ("/v1/allocate/batch", {"torques": [[1.0, 0.0, 0.5]]}),
    ("/v1/hold", {"gaze": {"horizontal_deg": 10.0, "vertical_deg": 0.0}}),
])
def test_a_body_without_strategy_is_still_the_default_strategy(client, path, body):
    # The spec requires strategy (so clients can discriminate); the server keeps its default.
    r = client.post(path, json=body)
    assert r.status_code == 200, r.text
    got = r.json()
    assert got.get("strategy", got.get("allocation", {}).get("strategy")) == "nonnegative_qp"


def test_security_states_the_optional_token_and_servers_are_listed(doc):
    assert doc["components"]["securitySchemes"]["HTTPBearer"] == {
        "type": "http", "scheme": "bearer", "description": doc["components"]["securitySchemes"]["HTTPBearer"]["description"]}
    assert doc["servers"] and all(s["url"] and s.get("description") for s in doc["servers"])
    # The token is optional (needed only with API_TOKEN set): the document's default, which every /v1
    # operation inherits; the public ones state that they need nothing.
    assert doc["security"] == [{}, {"HTTPBearer": []}]
    for method, path, op in _operations(doc):
        if path.startswith("/v1/"):
            assert "security" not in op, (method, path)
        else:
            assert op["security"] == [], (method, path)


def _error_kinds_raised() -> set[str]:
    """Every error kind the service's code can put in an error body."""
    kinds: set[str] = set()
    todo = [service_errors.ServiceError]
    while todo:
        cls = todo.pop()
        kinds.add(cls.error)
        todo.extend(cls.__subclasses__())
    kinds |= set(service_errors._HTTP_KINDS.values()) | {"http_error"}
    for f in (ROOT / "service").rglob("*.py"):
        text = f.read_text(encoding="utf-8")
        kinds |= set(re.findall(r"error_body\(\s*\"([a-z_]+)\"", text))
        kinds |= set(re.findall(r"^\s+error = \"([a-z_]+)\"", text, re.M))
    return kinds


def test_error_kinds_and_statuses_are_enums(doc):
    import service.costs  # noqa: F401 - its error classes register as ServiceError subclasses

    error = doc["components"]["schemas"]["ErrorResponse"]["properties"]["error"]
    assert set(error["enum"]) == set(ERROR_KINDS)
    missing = _error_kinds_raised() - set(ERROR_KINDS)
    assert not missing, f"error kinds the service sends but ErrorResponse.error does not list: {missing}"
    for where, s in _schemas(doc):
        status = s.get("properties", {}).get("status")
        if status is not None:
            branch = status.get("items", status)
            assert "enum" in branch or "const" in branch, f"{where}: status is not an enum"


def test_typed_responses_where_types_fit(doc):
    schemas = doc["components"]["schemas"]
    hold = schemas["HoldResponse"]["properties"]
    assert {b.get("$ref", "").rsplit("/", 1)[-1] for b in hold["physiology"]["anyOf"]} >= {"PhysiologyUsed"}
    assert {b.get("$ref", "").rsplit("/", 1)[-1] for b in hold["tissue"]["anyOf"]} >= {"TissueUsed"}
    gaze = schemas["ModelResponse"]["properties"]["gaze"]
    assert {"$ref": "#/components/schemas/FickGaze"} in gaze["anyOf"]
    for name in ("AllocationResponse", "BatchResponse", "CompareEntry"):
        assert schemas[name]["properties"]["options"]["additionalProperties"].get("anyOf"), name


def test_no_description_claims_a_list_where_the_server_refuses_one(doc, client):
    listing = client.get("/v1/strategies").json()
    for s in listing["strategies"]:
        for o in s["options"]:
            if o["kind"] in ("per_muscle", "axes", "muscle_rows"):
                assert "list in" not in o["doc"] and "| list" not in o["type"] and "[x, y, z]" not in o["type"], o
    for name, s in doc["components"]["schemas"].items():
        if name.endswith("Options"):
            for prop, ps in s["properties"].items():
                assert "for a list" not in ps.get("description", ""), (name, prop)
    r = client.post("/v1/allocate", json={"torque": [1, 0, 0], "strategy": "pseudo_inverse",
                                          "options": {"epsilon": [0.0] * 6}})
    assert r.status_code == 422 and r.json()["detail"][0]["field"].startswith("options.epsilon")


def test_a_temporal_recording_answer_validates_against_the_published_schema(doc, client):
    """The recording's manifest with the temporal allocation (options.temporal, allocation.temporal with
    its resolved settings, switches, limited samples) is typed too: the live answer fits the schema."""
    from service import examples

    body = {**examples.RECORDING["saccade"]["value"],
            "temporal": {"smoothing": 1.0, "rate_limit_N_per_s": 200.0, "activation_ms": "upat"}}
    r = client.post("/v1/recording", json=body)
    assert r.status_code == 200, r.text
    got = r.json()
    assert got["manifest"]["allocation"]["temporal"]["resolved"]["activation_ms"] == {"activation": 5.0,
                                                                                      "deactivation": 5.0}
    schema = doc["paths"]["/v1/recording"]["post"]["responses"]["200"]["content"]["application/json"]["schema"]
    problems = [f"{'/'.join(map(str, e.absolute_path))}: {e.message}" for e in _validator(doc, schema).iter_errors(got)]
    assert not problems, problems[:5]
