"""Clients generated from the checked-in openapi/openapi.json, used as an integrating lab would use them:
openapi-python-client (every operation and every schema generated, no warning; every endpoint called
through the generated functions against a real uvicorn, valid and invalid requests, errors parsed
into the typed ErrorResponse) and, where node and npm are available, openapi-typescript +
openapi-fetch (the client type-checked with tsc and run by node against the same server)."""

from __future__ import annotations

import importlib
import json
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from tools import npm_tools

from .conftest import make_client, start_live_server

ROOT = Path(__file__).resolve().parents[2]
SPEC = ROOT / "openapi" / "openapi.json"
PACKAGE = "eye_alloc_client"
TS_PROGRAM = Path(__file__).resolve().parent / "clients" / "smoke.ts"


def _snake(name: str) -> str:
    # openapi-python-client's module names: NonnegativeQPAllocate → nonnegative_qp_allocate.
    s = re.sub(r"([A-Z]+)([A-Z][a-z])", r"\1_\2", name)
    return re.sub(r"([a-z0-9])([A-Z])", r"\1_\2", s).lower()


@pytest.fixture(scope="module")
def spec() -> dict[str, Any]:
    return json.loads(SPEC.read_text())


@pytest.fixture(scope="module")
def generated(tmp_path_factory) -> tuple[Any, str]:
    """The client package generated from the checked-in spec (imported), and the generator's output."""
    out = tmp_path_factory.mktemp("pyclient")
    config = out / "config.yaml"
    # No post hooks: the generator would otherwise run ruff from PATH, and warn when it is not there.
    config.write_text(f"post_hooks: []\npackage_name_override: {PACKAGE}\n")
    run = subprocess.run(
        [sys.executable, "-c", "from openapi_python_client.cli import app; app()", "generate",
         "--path", str(SPEC), "--meta", "none", "--output-path", str(out / PACKAGE), "--config", str(config)],
        capture_output=True, text=True, timeout=120,
    )
    report = run.stdout + run.stderr
    assert run.returncode == 0, report
    sys.path.insert(0, str(out))
    try:
        yield importlib.import_module(PACKAGE), report
    finally:
        sys.path.remove(str(out))
        for name in [m for m in sys.modules if m == PACKAGE or m.startswith(PACKAGE + ".")]:
            del sys.modules[name]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    s = start_live_server(tmp_path_factory.mktemp("clients"))
    yield s
    s.stop()


def _api(pkg: Any, op_id: str) -> Any:
    for tag in ("allocation", "reference", "health"):
        try:
            return importlib.import_module(f"{pkg.__name__}.api.{tag}.{op_id}")
        except ModuleNotFoundError:
            continue
    raise AssertionError(f"no generated function for operation {op_id}")


def test_the_generator_drops_no_endpoint_and_no_model(generated, spec):
    pkg, report = generated
    # It reports what it cannot generate ("Endpoint will not be generated", "Unable to parse", duplicate
    # model names) as warnings; a clean spec gives none.
    assert "warning" not in report.lower() and "unable" not in report.lower(), report
    for path, ops in spec["paths"].items():
        for method, op in ops.items():
            module = _api(pkg, op["operationId"])
            assert hasattr(module, "sync_detailed"), (method, path)
    models = importlib.import_module(f"{PACKAGE}.models")
    missing = [n for n in spec["components"]["schemas"] if not hasattr(models, n)]
    assert not missing, f"schemas with no generated model: {missing}"


def _body(pkg: Any, op: dict[str, Any], value: dict[str, Any]) -> Any:
    """The generated model of ``value`` for the request body of ``op`` (by its discriminator)."""
    models = importlib.import_module(f"{pkg.__name__}.models")
    schema = op["requestBody"]["content"]["application/json"]["schema"]
    if "$ref" in schema:
        ref = schema["$ref"]
    else:
        ref = schema["discriminator"]["mapping"][value["strategy"]]
    body = getattr(models, ref.rsplit("/", 1)[1]).from_dict(value)
    # The generated model keeps every field of the body (a map it cannot type would lose its keys).
    assert body.to_dict() == value, (ref, value)
    return body


def test_every_example_request_through_the_generated_functions(generated, spec, server):
    """Every request example of the spec, sent by the generated function of its operation to a real
    uvicorn with the token; each 200 answer parsed into its generated model."""
    pkg, _ = generated
    models = importlib.import_module(f"{PACKAGE}.models")
    client = pkg.AuthenticatedClient(base_url=server.url, token=server.token, raise_on_unexpected_status=True,
                                     timeout=60.0)
    sent = 0
    for path, ops in spec["paths"].items():
        for method, op in ops.items():
            fn = _api(pkg, op["operationId"])
            ok = op["responses"]["200"]["content"]["application/json"]["schema"]["$ref"].rsplit("/", 1)[1]
            if "requestBody" in op:
                calls = [{"body": _body(pkg, op, ex["value"])}
                         for ex in op["requestBody"]["content"]["application/json"]["examples"].values()]
            else:
                calls = [{}]
            for kwargs in calls:
                r = fn.sync_detailed(client=client, **kwargs)
                assert r.status_code == 200, (path, r.content[:500])
                assert isinstance(r.parsed, getattr(models, ok)), (path, type(r.parsed))
                # Parsed and written back: what the server sent, field for field (nulls included).
                assert r.parsed.to_dict() == json.loads(r.content), path
                sent += 1
    assert sent >= 15  # 11 request examples, 4 GET endpoints


def test_typed_answers_and_typed_errors(generated, server):
    pkg, _ = generated
    m = importlib.import_module(f"{PACKAGE}.models")
    allocate = _api(pkg, "allocate")
    client = pkg.AuthenticatedClient(base_url=server.url, token=server.token, timeout=60.0)

    r = allocate.sync_detailed(client=client, body=m.NonnegativeQPAllocate(
        torque=[1.0, 0.0, 0.5], strategy="nonnegative_qp",
        options=m.NonnegativeQPOptions.from_dict({"upper": {"SO": 1.0}})))
    a = r.parsed
    assert isinstance(a, m.AllocationResponse)
    assert a.status == m.AllocationResponseStatus.OPTIMAL and a.gaze is None and a.residual_norm < 1e-6
    assert set(a.tensions.to_dict()) == set(a.muscles)

    # Invalid input: a 422, parsed into the typed error with its enum kind and the field's path.
    r = allocate.sync_detailed(client=client, body=m.PseudoInverseAllocate.from_dict(
        {"torque": [1.0, 0.0, 0.0], "strategy": "pseudo_inverse", "options": {"epsilon": 0.0}}))
    assert r.status_code == 200
    bad = m.NonnegativeQPAllocate.from_dict({"torque": [1.0, 0.0, 0.0], "strategy": "nonnegative_qp"})
    bad.torque = [1.0, 0.0]
    r = allocate.sync_detailed(client=client, body=bad)
    assert r.status_code == 422 and isinstance(r.parsed, m.ErrorResponse)
    assert r.parsed.error == m.ErrorResponseError.VALIDATION_ERROR
    assert r.parsed.detail[0].field == "torque"
    bad = m.NonnegativeQPAllocate.from_dict({"torque": [1.0, 0.0, 0.0], "strategy": "nonnegative_qp",
                                             "options": {"upper": {"XX": 1.0}}})
    r = allocate.sync_detailed(client=client, body=bad)
    assert r.status_code == 422 and r.parsed.detail[0].field.startswith("options.upper")

    r = _api(pkg, "get_model").sync_detailed(client=client, horizontal_deg=99.0)
    assert r.status_code == 422 and r.parsed.error == m.ErrorResponseError.VALIDATION_ERROR

    # Without the token, on a server that sets API_TOKEN: a typed 401; the plain Client is accepted by
    # every generated function (the token is optional in the spec).
    r = allocate.sync_detailed(client=pkg.Client(base_url=server.url), body=bad)
    assert r.status_code == 401 and r.parsed.error == m.ErrorResponseError.UNAUTHORIZED

    # Hold and model answers typed through their nested objects.
    h = _api(pkg, "hold").sync_detailed(client=client, body=m.NonnegativeQPHold.from_dict(
        {"gaze": {"horizontal_deg": 15.0, "vertical_deg": 0.0}, "strategy": "nonnegative_qp"})).parsed
    assert isinstance(h.physiology, m.PhysiologyUsed) and isinstance(h.tissue, m.TissueUsed)
    assert h.status == m.HoldResponseStatus.OPTIMAL
    g = _api(pkg, "get_model").sync_detailed(client=client, horizontal_deg=10.0, vertical_deg=0.0).parsed
    assert isinstance(g.gaze, m.FickGaze) and g.gaze.horizontal_deg == 10.0


def test_sequence_and_recording_answers_are_typed(generated, server):
    """The endpoints added after the first clients: a sequence's per-step limits and resolved temporal
    options, a recording's saccades and manifest come back as generated models, and a sequence with a
    strategy that has no temporal form is a typed 422 naming the valid choices."""
    pkg, _ = generated
    m = importlib.import_module(f"{PACKAGE}.models")
    client = pkg.AuthenticatedClient(base_url=server.url, token=server.token, timeout=60.0)
    sequence = _api(pkg, "allocate_sequence")
    r = sequence.sync_detailed(client=client, body=m.NonnegativeQPSequence.from_dict({
        "torques": [[0.0, 0.0, 2.0], [0.0, 0.0, 40.0], [0.0, 0.0, 40.0]], "dt_s": 0.001, "strategy": "nonnegative_qp",
        "temporal": {"rate_limit_N_per_s": 100.0}}))
    assert r.status_code == 200, r.content[:400]
    s = r.parsed
    assert isinstance(s, m.SequenceResponse) and isinstance(s.temporal, m.TemporalUsed)
    assert s.temporal.rate_limit_n_per_s.to_dict() == {mu: 100.0 for mu in s.muscles}
    assert len(s.limits) == len(s.switched) == 3
    # 0.1 N per 1 ms step: the jump to 40 N·mm of adduction is rate-limited in the step that asks for it.
    assert "rate" in s.limits[1].to_dict().values(), [x.to_dict() for x in s.limits]
    r = sequence.sync_detailed(client=client, body=m.MinActivationSequence.from_dict(
        {"torques": [[1.0, 0.0, 0.0]], "strategy": "min_activation"}))
    assert r.status_code == 200 and r.parsed.n == 1
    wrong = m.NonnegativeQPSequence.from_dict({"torques": [[1.0, 0.0, 0.0]], "strategy": "nonnegative_qp"})
    wrong.strategy = "pseudo_inverse"
    r = sequence.sync_detailed(client=client, body=wrong)
    assert r.status_code == 422 and isinstance(r.parsed, m.ErrorResponse), r.content[:400]
    assert r.parsed.detail[0].field == "strategy" and "min_activation" in r.parsed.message, r.content[:400]

    t = [0.001 * k for k in range(80)]
    rec = _api(pkg, "recording").sync_detailed(client=client, body=m.NonnegativeQPRecording.from_dict({
        "eye": "left", "strategy": "nonnegative_qp", "times_s": t, "margin_ms": 0.0,
        "rightward_deg": [8.0 / (1.0 + 2.718281828 ** (-(x - 0.04) / 0.006)) for x in t],
        "upward_deg": [0.0] * len(t)}))
    assert rec.status_code == 200, rec.content[:400]
    got = rec.parsed
    assert isinstance(got.manifest, m.RecordingManifest) and got.manifest.input_.eye == m.RecordingInputEye.LEFT
    assert got.manifest.input_.n_samples == 80 and got.manifest.samples.total == 80
    assert got.saccades and all(isinstance(x, m.RecordingSaccade) for x in got.saccades)
    assert got.saccades[0].agonist == "MR"  # rightward for a left eye: adduction, the medial rectus


def test_the_plain_client_works_without_a_token_where_none_is_set(generated):
    pkg, _ = generated
    m = importlib.import_module(f"{PACKAGE}.models")
    client = pkg.Client(base_url="http://testserver").set_httpx_client(make_client())
    r = _api(pkg, "allocate_batch").sync_detailed(client=client, body=m.MinActivationBatch.from_dict(
        {"torques": [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]], "strategy": "min_activation"}))
    assert r.status_code == 200 and r.parsed.n == 2
    assert r.parsed.status == [m.BatchResponseStatusItem.OPTIMAL] * 2


# ------------------------------------------------------------------------------------- TypeScript


@pytest.fixture(scope="module")
def node_tools() -> Path:
    try:
        return npm_tools.ensure()
    except npm_tools.NodeToolsUnavailable as exc:
        if os.environ.get("REQUIRE_NODE_TOOLS") == "1":
            pytest.fail(f"REQUIRE_NODE_TOOLS=1 but the npm tools are unavailable: {exc}")
        pytest.skip(f"TypeScript client not tested: {exc}")


def test_typescript_client_type_checks_and_runs(node_tools, server, tmp_path):
    """openapi-typescript types from the checked-in spec; a small program (tests/service/clients/smoke.ts)
    through openapi-fetch: tsc --strict accepts it, and a body that names a muscle with a string, or
    omits the strategy, is a type error; node runs it against the live server."""
    work = tmp_path / "ts"
    work.mkdir()
    (work / "node_modules").symlink_to(node_tools.parent)
    # --default-non-nullable false: a field with a default stays optional in request bodies (the tool's
    # default makes it required, which suits responses only; docs/clients.md).
    gen = subprocess.run([str(node_tools / "openapi-typescript"), str(SPEC), "--default-non-nullable", "false",
                          "-o", str(work / "api.d.ts")],
                         capture_output=True, text=True, timeout=120)
    assert gen.returncode == 0, gen.stdout + gen.stderr
    (work / "smoke.ts").write_text(TS_PROGRAM.read_text())
    (work / "package.json").write_text('{"type": "module"}\n')
    tsc = [str(node_tools / "tsc"), "--strict", "--target", "es2022", "--module", "nodenext",
           "--moduleResolution", "nodenext", "--skipLibCheck"]
    # What the types must refuse, type-checked with the program in one tsc run (errors only there; the
    # program's JavaScript is emitted regardless).
    (work / "wrong.ts").write_text(
        'import type { components } from "./api.js";\n'
        'type A = components["schemas"]["NonnegativeQPAllocate"];\n'
        'export const a: A = { torque: [1, 0, 0], strategy: "nonnegative_qp", options: { upper: { SO: "half" } } };\n'
        'export const b: A = { torque: [1, 0, 0] };\n'
    )
    run = subprocess.run([*tsc, "smoke.ts", "wrong.ts"], cwd=work, capture_output=True, text=True, timeout=120)
    errors = [line for line in run.stdout.splitlines() if ": error TS" in line]
    assert run.returncode != 0 and errors, run.stdout + run.stderr
    assert not [e for e in errors if not e.startswith("wrong.ts(")], run.stdout  # the program itself is clean
    assert {e.split(",")[0] for e in errors} == {"wrong.ts(3", "wrong.ts(4"}, run.stdout

    run = subprocess.run(["node", "smoke.js"], cwd=work, capture_output=True, text=True, timeout=60,
                         env={**os.environ, "BASE_URL": server.url, "API_TOKEN": server.token})
    assert run.returncode == 0, run.stdout + run.stderr
    out = json.loads(run.stdout.strip().splitlines()[-1])
    assert out["status"] == "optimal" and out["error"] == "validation_error" and out["unauthorized"] == 401
    assert out["strategies"] >= 4
