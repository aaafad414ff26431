"""The strategy registry is the service's single source of truth.

* A strategy defined in one (test-only) module and registered with ``register_strategy`` is served
  by a freshly created app — allocate, batch, compare, hold, its options validated with their limits
  and choices, over TestClient and over a real uvicorn — with no edit to the service.
* The service's strategy, option, backend and method choices are the library's registries.
"""

from __future__ import annotations

import math
import sys

import httpx
import numpy as np
import pytest

import allocator
from service.schemas.options import accepted_forms
from allocator.formulations import STRATEGIES, register_strategy, unregister_strategy
from allocator.solvers import ALIASES, ALL_BACKENDS
from allocator.formulations.min_activation import METHODS
from service.schemas.requests import request_schemas

from .conftest import make_client, start_live_server
from .toy_strategy import CRITERIA, NORMALISATIONS, ToyMinNorm

TORQUE = [0.4, -0.2, 1.0]


@pytest.fixture
def toy_registry():
    """The library registry with the toy strategy added, restored afterwards (no leak into other tests)."""
    before = dict(STRATEGIES)
    register_strategy(ToyMinNorm)
    try:
        yield
    finally:
        unregister_strategy(ToyMinNorm.name)
        assert STRATEGIES == before


@pytest.fixture
def toy_client(toy_registry):
    return make_client()


def _residual(forces: dict[str, float], gaze=None) -> float:
    m = allocator.EyeModel.default()
    F = np.array([forces[k] for k in m.muscles])
    return float(np.linalg.norm(m.moment_matrix(gaze) @ F - np.array(TORQUE)))


def test_a_registered_strategy_is_served_with_no_service_edit(toy_client):
    r = toy_client.post("/v1/allocate", json={"torque": TORQUE, "strategy": "toy_min_norm",
                                               "options": {"weights": {"SO": 2.0}, "p": 3.5, "criterion": "min_max"}})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["strategy"] == "toy_min_norm" and body["backend"] == "numpy_solve"
    assert body["options"] == {"weights": {"SO": 2.0}, "p": 3.5, "criterion": "min_max"}
    assert body["residual_norm"] < 1e-9 and _residual(body["forces"]) < 1e-9
    # The same answer as the library's, computed independently of the service
    lib = allocator.allocate(TORQUE, strategy="toy_min_norm", weights={"SO": 2.0})
    for k, v in zip(lib.muscles, lib.forces):
        assert math.isclose(body["forces"][k], float(v), rel_tol=1e-12, abs_tol=1e-15)


def test_every_strategy_endpoint_takes_the_new_strategy(toy_client):
    gaze = {"horizontal_deg": 10.0, "vertical_deg": -5.0}
    b = toy_client.post("/v1/allocate/batch", json={"torques": [TORQUE, [0, 0, 1]], "strategy": "toy_min_norm",
                                                     "gaze": gaze})
    assert b.status_code == 200, b.text
    assert b.json()["strategy"] == "toy_min_norm" and max(b.json()["residual_norm"]) < 1e-9
    c = toy_client.post("/v1/compare", json={"torques": [TORQUE]})
    assert c.status_code == 200, c.text
    assert [e["strategy"] for e in c.json()["results"]] == list(STRATEGIES)  # default: every strategy
    h = toy_client.post("/v1/hold", json={"gaze": gaze, "strategy": "toy_min_norm", "options": {"normalise": "none"}})
    assert h.status_code == 200, h.text
    assert h.json()["allocation"]["strategy"] == "toy_min_norm"
    s = toy_client.get("/v1/strategies").json()
    assert [x["name"] for x in s["strategies"]] == list(STRATEGIES)


@pytest.mark.parametrize(
    ("options", "field", "words"),
    [
        ({"p": 1.0}, "options.p", "> 1"),
        ({"p": 10.5}, "options.p", "≤ 10"),
        ({"p": "two"}, "options.p", "number"),
        ({"criterion": "quadratic"}, "options.criterion", "polynomial"),
        ({"normalise": "max"}, "options.normalise", "max_force"),
        ({"weights": {"XX": 1.0}}, "options.weights", "LR"),
        ({"upper": 250.0}, "options.upper", "≤ 100"),
        ({"backend": "osqp"}, "options.backend", "not a known field"),
    ],
)
def test_the_new_strategy_options_are_validated_from_its_spec(toy_client, options, field, words):
    r = toy_client.post("/v1/allocate", json={"torque": TORQUE, "strategy": "toy_min_norm", "options": options})
    assert r.status_code == 422, r.text
    d = r.json()["detail"][0]
    assert d["field"].startswith(field), d
    assert words in d["msg"], d


def test_the_published_schema_of_the_new_strategy(toy_client):
    doc = toy_client.get("/openapi.json").json()
    schemas = doc["components"]["schemas"]
    opts = schemas["ToyMinNormOptions"]["properties"]
    assert set(opts) == {s.name for s in ToyMinNorm.options_spec}
    assert opts["criterion"]["enum"] == list(CRITERIA) and opts["normalise"]["enum"] == list(NORMALISATIONS)
    assert opts["p"]["exclusiveMinimum"] == 1.0 and opts["p"]["maximum"] == 10.0
    assert "dimensionless" in opts["p"]["description"] and "Unit: N." in opts["upper"]["description"]
    for suffix in ("Allocate", "Batch", "Entry", "Hold"):
        assert f"ToyMinNorm{suffix}" in schemas
    # operation ids do not depend on the strategies
    ids = {op["operationId"] for ops in doc["paths"].values() for op in ops.values()}
    assert {"allocate", "allocate_batch", "compare_strategies", "hold"} <= ids


def test_an_unregistered_strategy_is_gone_from_new_apps(toy_registry):
    unregister_strategy(ToyMinNorm.name)
    try:
        r = make_client().post("/v1/allocate", json={"torque": TORQUE, "strategy": "toy_min_norm"})
        assert r.status_code == 422
        assert r.json()["detail"][0]["choices"] == list(STRATEGIES)
    finally:
        register_strategy(ToyMinNorm)


def test_register_strategy_checks_the_class():
    class NoTolerance(ToyMinNorm):
        name = "no_tolerance"
        options_spec = ToyMinNorm.options_spec[:-1]

    class Taken(ToyMinNorm):
        name = "nonnegative_qp"

    with pytest.raises(ValueError, match="TOLERANCE_SPEC"):
        register_strategy(NoTolerance)
    with pytest.raises(ValueError, match="already registered"):
        register_strategy(Taken)
    with pytest.raises(TypeError):
        register_strategy(object)  # type: ignore[arg-type]
    assert "no_tolerance" not in STRATEGIES and STRATEGIES["nonnegative_qp"] is not Taken


def test_the_new_strategy_over_a_real_uvicorn(tmp_path):
    server = start_live_server(tmp_path, app="tests.service.toy_app:create_app")
    try:
        r = httpx.post(f"{server.url}/v1/allocate", headers=server.headers, timeout=30,
                       json={"torque": TORQUE, "strategy": "toy_min_norm", "options": {"p": 2.5}})
        assert r.status_code == 200, r.text
        assert r.json()["strategy"] == "toy_min_norm" and r.json()["residual_norm"] < 1e-9
        bad = httpx.post(f"{server.url}/v1/allocate", headers=server.headers, timeout=30,
                         json={"torque": TORQUE, "strategy": "toy_min_norm", "options": {"p": 0.5}})
        assert bad.status_code == 422 and bad.json()["detail"][0]["field"] == "options.p"
    finally:
        assert server.stop() == 0, server.log()
    assert "toy_min_norm" not in STRATEGIES  # the uvicorn process registered it, not this one


# ------------------------------------------------------------------ service choices = library registries


def test_the_service_strategies_are_the_registry(client):
    assert request_schemas().strategies == tuple(STRATEGIES)
    r = client.post("/v1/allocate", json={"torque": TORQUE, "strategy": "magic"})
    assert r.status_code == 422
    d = r.json()["detail"][0]
    assert d["field"] == "strategy" and d["choices"] == list(STRATEGIES)
    with pytest.raises(allocator.UnknownStrategyError) as exc:
        allocator.allocate(TORQUE, strategy="magic")
    assert list(exc.value.choices) == d["choices"]  # the same typed error, the same choices
    assert d["msg"] == exc.value.message


def test_the_service_options_and_choices_are_the_specs(client):
    doc = client.get("/openapi.json").json()
    schemas = doc["components"]["schemas"]
    for name, cls in STRATEGIES.items():
        props = schemas[f"{cls.__name__}Options"]["properties"]
        assert set(props) == {s.name for s in cls.options_spec}, name
        for spec in cls.options_spec:
            p = props[spec.name]
            assert p.get("default") == spec.default or (p.get("default") is None and spec.default is None), spec.name
            if spec.choices is not None:
                enum = p["enum"] if "enum" in p else next(x["enum"] for x in p["anyOf"] if "enum" in x)
                assert enum == list(spec.choices), (name, spec.name)
    assert schemas["NonnegativeQPOptions"]["properties"]["backend"]["enum"] == list(ALL_BACKENDS) + list(ALIASES)
    assert schemas["MinActivationOptions"]["properties"]["method"]["enum"] == list(METHODS)
    group = schemas["PseudoInverseOptions"]["properties"]["group"]
    assert next(x["enum"] for x in group["anyOf"] if "enum" in x) == list(allocator.GROUPS)


def test_the_listed_backends_are_the_installed_ones(client):
    s = client.get("/v1/strategies").json()
    assert s["backends"] == list(allocator.backends())
    lib = allocator.strategies()
    assert [x["name"] for x in s["strategies"]] == [x["name"] for x in lib]
    for served, want in zip(s["strategies"], lib):
        for o, w in zip(served["options"], want["options"], strict=True):
            # ``type`` as a request body takes the option (the library also takes lists per muscle).
            assert {k: o[k] for k in w} == {**w, "type": accepted_forms(w["kind"], w["type"])}
            # keys the library leaves out are filled by the response model with null / false
            assert all(o[k] in (None, False) for k in set(o) - set(w)), o
    r = client.post("/v1/allocate", json={"torque": TORQUE, "options": {"backend": "quadprog"}})
    if "quadprog" not in allocator.backends():  # a known backend not installed: the library's 422
        assert r.status_code == 422 and r.json()["detail"][0]["choices"] == list(allocator.backends())
    else:
        assert r.status_code == 200
