"""Settings from the environment, CORS, and the registration list of routers."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from service.app import PUBLIC_ROUTERS, create_app, v1_routers
from service.schemas.requests import request_schemas
from service.settings import Settings

from .conftest import make_client

ENV = ("HOST", "PORT", "WORKERS", "BATCH_LIMIT", "BODY_LIMIT_BYTES", "DEFAULT_MODEL", "API_TOKEN", "CORS_ORIGINS",
       "SOLVE_TIMEOUT_S", "COST_BUDGET_S", "MAX_CONCURRENT_SOLVES")


@pytest.fixture()
def env(monkeypatch):
    for name in ENV:
        monkeypatch.delenv(name, raising=False)
    return monkeypatch


def test_defaults(env):
    s = Settings()
    assert (s.host, s.port, s.workers, s.batch_limit) == ("127.0.0.1", 8000, 1, 100_000)
    assert s.body_limit_bytes == 16 * 1024 * 1024 and s.default_model == "miller_demer"
    assert s.api_token is None and s.cors_origins == [] and s.solve_timeout_s == 30.0
    assert s.cost_budget_s == 30.0 and s.max_concurrent_solves >= 2


def test_every_variable_is_read_from_the_environment(env):
    values = {"HOST": "0.0.0.0", "PORT": "9001", "WORKERS": "3", "BATCH_LIMIT": "10", "BODY_LIMIT_BYTES": "4096",
              "DEFAULT_MODEL": "volkmann", "API_TOKEN": "abc", "CORS_ORIGINS": "http://a.test, http://b.test",
              "SOLVE_TIMEOUT_S": "2.5", "COST_BUDGET_S": "7.5", "MAX_CONCURRENT_SOLVES": "3"}
    for k, v in values.items():
        env.setenv(k, v)
    s = Settings()
    assert (s.host, s.port, s.workers, s.batch_limit, s.body_limit_bytes) == ("0.0.0.0", 9001, 3, 10, 4096)
    assert s.default_model == "volkmann" and s.api_token.get_secret_value() == "abc"
    assert s.cors_origins == ["http://a.test", "http://b.test"] and s.solve_timeout_s == 2.5
    assert s.cost_budget_s == 7.5 and s.max_concurrent_solves == 3
    assert "abc" not in repr(s)  # the token is a secret


def test_empty_token_means_no_token(env):
    env.setenv("API_TOKEN", "  ")
    assert Settings().api_token is None


@pytest.mark.parametrize(("name", "value"), [("PORT", "0"), ("DEFAULT_MODEL", "nope"), ("BATCH_LIMIT", "0"),
                                             ("SOLVE_TIMEOUT_S", "-1"), ("WORKERS", "x"), ("COST_BUDGET_S", "0"),
                                             ("MAX_CONCURRENT_SOLVES", "0")])
def test_bad_values_stop_start_up_naming_the_variable(env, name, value):
    env.setenv(name, value)
    with pytest.raises(ValidationError, match=name.lower()):
        create_app()


def test_default_model_setting_is_used():
    c = make_client(default_model="volkmann")
    assert c.post("/v1/allocate", json={"torque": [1, 0, 0]}).json()["model"] == "volkmann"
    assert c.get("/v1/model").json()["name"] == "volkmann"


def test_cors_only_when_configured():
    pre = {"Origin": "http://app.test", "Access-Control-Request-Method": "POST"}
    c = make_client(cors_origins=["http://app.test"])
    r = c.options("/v1/allocate", headers=pre)
    assert r.status_code == 200 and r.headers["access-control-allow-origin"] == "http://app.test"
    r = c.post("/v1/allocate", json={"torque": [1, 0, 0]}, headers={"Origin": "http://app.test"})
    assert r.headers["access-control-allow-origin"] == "http://app.test"
    r = make_client().post("/v1/allocate", json={"torque": [1, 0, 0]}, headers={"Origin": "http://app.test"})
    assert "access-control-allow-origin" not in r.headers


def test_registration_lists_cover_every_route():
    app = create_app(Settings(api_token=None))
    served = set(app.openapi()["paths"])
    v1 = v1_routers(request_schemas())
    listed = {r.path for router in v1 + PUBLIC_ROUTERS for r in router.routes}
    assert listed == served
    assert all(r.path.startswith("/v1/") for router in v1 for r in router.routes)
    assert not any(r.path.startswith("/v1/") for router in PUBLIC_ROUTERS for r in router.routes)
