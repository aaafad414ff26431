"""The real server: uvicorn in a subprocess on a free 127.0.0.1 port, called with httpx, then a
schemathesis run against the spec it serves, then a clean shutdown. Tests run in file order."""

from __future__ import annotations

import httpx
import pytest
import schemathesis
from schemathesis.config import SchemathesisConfig

from allocator.formulations import STRATEGIES
from service.schemas.batch import BatchResponse
from service.schemas.compare import CompareResponse

from .conftest import start_live_server


@pytest.fixture(scope="module")
def http(live_server):
    with httpx.Client(base_url=live_server.url, headers=live_server.headers, timeout=30.0) as c:
        yield c


def test_single_allocation(http):
    r = http.post("/v1/allocate", json={"torque": [1.0, 0.0, 0.0], "gaze": {"horizontal_deg": 10, "vertical_deg": 0}})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["status"] == "optimal"
    assert set(body["tensions"]) == {"LR", "MR", "SR", "IR", "SO", "IO"}
    assert all(v >= 0 for v in body["forces"].values())
    assert body["produced_torque"] == pytest.approx([1.0, 0.0, 0.0], abs=1e-9)


def test_batch(http):
    torques = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [300.0, 0.0, 0.0]]
    r = http.post("/v1/allocate/batch", json={"torques": torques})
    assert r.status_code == 200, r.text
    body = BatchResponse.model_validate(r.json())
    assert body.n == 4 and len(body.tensions) == 4
    assert body.status == ["optimal", "optimal", "optimal", "unattainable"]
    assert body.residual_norm[3] > 100.0  # 300 N·mm is far beyond what the muscles produce


def test_compare(http):
    r = http.post("/v1/compare", json={"torques": [[1.0, 0.0, 1.0]]})
    assert r.status_code == 200, r.text
    body = CompareResponse.model_validate(r.json())
    assert [e.label for e in body.results] == list(STRATEGIES)
    qp, minact = body.results[1].allocations[0], body.results[2].allocations[0]
    assert len(minact.active) <= len(qp.active)


def test_invalid_request_and_missing_token(http, live_server):
    r = http.post("/v1/allocate", content=b'{"torque": [NaN, 0, 0]}', headers={"content-type": "application/json"})
    assert r.status_code == 422
    assert r.json()["detail"][0]["field"] == "torque[0]"
    r = httpx.post(f"{live_server.url}/v1/allocate", json={"torque": [1, 0, 0]})
    assert r.status_code == 401
    assert r.headers["www-authenticate"] == "Bearer"
    assert httpx.get(f"{live_server.url}/readyz").json()["status"] == "ready"  # health needs no token


def _default_strategy_rule(live_server):
    """The one documented leniency of the request schemas: the spec requires ``strategy`` in every
    member of a strategy union (a discriminator, so generated clients pick the member), while the
    server reads a body without it as the default strategy (docs/service.md). A body that omits
    ``strategy`` and is valid once the default is filled in is therefore not schema-violating data the
    server should have refused; every other violation still is."""
    import jsonschema

    from allocator.formulations import DEFAULT_STRATEGY

    doc = httpx.get(f"{live_server.url}/openapi.json", headers=live_server.headers).json()

    def lenient(label: str, body) -> bool:
        if not isinstance(body, dict) or "strategy" in body:
            return False
        method, path = label.split(" ", 1)
        op = doc["paths"].get(path, {}).get(method.lower(), {})
        schema = op.get("requestBody", {}).get("content", {}).get("application/json", {}).get("schema")
        if schema is None:
            return False
        validator = jsonschema.Draft202012Validator({**schema, "components": doc["components"]})
        return validator.is_valid({**body, "strategy": DEFAULT_STRATEGY})

    return lenient


def run_schemathesis(live_server, *, max_examples: int, seed: int) -> tuple[dict[str, int], list[str], set[str]]:
    """Run schemathesis's engine (examples, coverage and fuzzing phases, as its CLI does) against
    the live server's spec. Returns (status counts, failure descriptions, operations tested)."""
    from schemathesis import engine
    from schemathesis.engine import Status, events

    config = SchemathesisConfig.from_dict({
        "seed": seed,
        "headers": live_server.headers,
        "generation": {"max-examples": max_examples, "mode": "all"},
        "phases": {"stateful": {"enabled": False}},
        # A schema-valid request can still be refused with 422 by a rule the schema cannot state
        # (a gazes list as long as torques, lower ≤ upper): that check does not apply here.
        "checks": {"positive_data_acceptance": {"enabled": False}},
    })
    schema = schemathesis.openapi.from_url(f"{live_server.url}/openapi.json", config=config)
    counts: dict[str, int] = {}
    failures: list[str] = []
    tested: set[str] = set()
    lenient = _default_strategy_rule(live_server)
    for event in engine.from_schema(schema).execute():
        if isinstance(event, events.ScenarioFinished):
            counts[event.status.value] = counts.get(event.status.value, 0) + 1
            if event.status != Status.SKIP:
                tested.add(event.recorder.label)
            for case_id, checks in event.recorder.checks.items():
                for check in checks:
                    if check.status == Status.FAILURE:
                        node = event.recorder.cases.get(case_id)
                        if check.name == "negative_data_rejection" and node is not None and lenient(
                                event.recorder.label, node.value.body):
                            continue
                        info = check.failure_info
                        failures.append(f"{event.recorder.label}: {check.name}: {info.failure.title if info else ''}"
                                        f"\n  {info.code_sample if info else ''}")
        elif isinstance(event, (events.NonFatalError, events.FatalError)):
            failures.append(f"engine error: {getattr(event, 'info', None) or getattr(event, 'exception', None)}")
    return counts, failures, tested


# Every operation through three phases is ~4 min of requests on a quiet 2-core machine (the sequence and
# recording endpoints solve what they are sent): the suite's 300 s hang guard is too close for this one.
@pytest.mark.timeout(900)
def test_schemathesis(live_server):
    """Every operation, examples + coverage + fuzzing, positive and negative data (fixed seed,
    20 examples per operation): no 5xx, documented status codes and content types, responses that
    conform to the schema, invalid data rejected, the bearer token enforced."""
    counts, failures, tested = run_schemathesis(live_server, max_examples=20, seed=20200410)
    assert not failures, "\n".join(failures[:20])
    paths = {f"{m.upper()} {p}" for p, ops in httpx.get(f"{live_server.url}/openapi.json").json()["paths"].items()
             for m in ops}
    assert tested == paths
    assert counts.get("success", 0) >= len(paths)


def test_clean_shutdown(tmp_path):
    """A server that has answered (a solve on the loop, one in a solver process, a 422) stops with exit
    status 0 and no traceback. Its own server: stopping the module's shared one would end the other
    tests' server whenever random order runs this one first."""
    server = start_live_server(tmp_path)
    try:
        with httpx.Client(base_url=server.url, headers=server.headers, timeout=120) as c:
            assert c.post("/v1/allocate", json={"torque": [1, 0, 0]}).status_code == 200
            assert c.post("/v1/allocate/batch", json={"torques": [[1, 0, 0]] * 3000}).status_code == 200
            assert c.post("/v1/allocate", json={"torque": [1, 0]}).status_code == 422
    finally:
        code = server.stop()
    live_server = server
    log = live_server.log()
    assert code == 0, log
    assert "Application shutdown complete" in log
    assert "Traceback" not in log
