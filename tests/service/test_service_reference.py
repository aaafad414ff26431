"""GET /v1/strategies, GET /v1/model, GET /healthz, GET /readyz."""

from __future__ import annotations

import numpy as np
import pytest

import allocator
from allocator.groups import group_off_muscles
from allocator.model import resolve_model
from service import adapter
from service.schemas.model import ModelResponse
from service.schemas.strategies import StrategiesResponse


def test_strategies_lists_options_with_types_defaults_units(client):
    r = client.get("/v1/strategies")
    assert r.status_code == 200
    body = StrategiesResponse.model_validate(r.json())
    assert [s.name for s in body.strategies] == ["pseudo_inverse", "nonnegative_qp", "min_activation", "recruitment"]
    qp = next(s for s in body.strategies if s.name == "nonnegative_qp")
    upper = next(o for o in qp.options if o.name == "upper")
    # The default is the model's reference maximum force (EyeModel.reference_max_force), so none is listed.
    assert (upper.default, upper.unit) == (None, "N") and "reference maximum force" in upper.doc
    backend = next(o for o in qp.options if o.name == "backend")
    # The library's choices are the installed backends plus the accepted alias of the default.
    assert backend.choices == list(allocator.backends()) + ["active_set"] and list(allocator.backends()) == body.backends
    assert {g.name: g.muscles_off for g in body.groups} == {
        g: list(group_off_muscles(g)) for g in allocator.GROUPS}


def test_model_at_primary_position(client):
    r = client.get("/v1/model")
    body = ModelResponse.model_validate(r.json())
    m = allocator.EyeModel.default()
    assert body.name == m.name and body.content_hash == m.content_hash and body.gaze is None
    assert np.allclose(body.moment_matrix, m.moment_matrix())
    lr = r.json()["by_muscle"]["LR"]
    assert lr["lambda"] == 1.0 and lr["max_force_N"] == pytest.approx(1.471)
    assert lr["moment_column_mm"] == pytest.approx(m.moment_matrix()[:, 0].tolist())
    assert set(body.available_models) == set(allocator.bundled_models())
    assert body.globe.inertia_kg_mm2 == pytest.approx(m.inertia_kg_mm2)


def test_model_at_a_gaze_for_the_left_eye(client):
    r = client.get("/v1/model", params={"horizontal_deg": 20, "vertical_deg": -5, "eye": "left", "model": "volkmann"})
    body = ModelResponse.model_validate(r.json())
    m = resolve_model("volkmann", "left")
    gaze = {"horizontal_deg": 20.0, "vertical_deg": -5.0}
    assert body.eye == "left" and body.gaze is not None and body.gaze.model_dump() == gaze
    assert np.allclose(body.moment_matrix, m.moment_matrix(gaze))
    assert body.by_muscle["SO"].path_length_mm == pytest.approx(float(m.path_lengths(gaze)[4]))
    assert body.by_muscle["LR"].insertion_mm[0] < 0  # mirrored: the temporal side is −x for a left eye


@pytest.mark.parametrize(
    ("params", "field"),
    [({"horizontal_deg": 51}, "horizontal_deg"), ({"vertical_deg": "nan"}, "vertical_deg"),
     ({"vertical_deg": "up"}, "vertical_deg"), ({"eye": "x"}, "eye"), ({"gaze": "1"}, "gaze")],
)
def test_model_query_errors(client, params, field):
    r = client.get("/v1/model", params=params)
    assert r.status_code == 422
    assert r.json()["detail"][0]["field"] == field


def test_health_and_readiness(client):
    assert client.get("/healthz").json() == {"status": "ok"}
    body = client.get("/readyz").json()
    assert body["status"] == "ready" and body["problems"] == []
    assert body["model"] == "miller_demer" and "dual_newton" in body["backends"]


def test_readiness_reports_a_broken_solver(client, monkeypatch):
    def broken(*a, **k):
        raise RuntimeError("no solver")

    monkeypatch.setattr(allocator, "allocate", broken)
    r = client.get("/readyz")
    assert r.status_code == 503
    assert r.json()["status"] == "not_ready" and "no solver" in r.json()["problems"][0]
    assert client.get("/healthz").status_code == 200  # liveness does not depend on the solver


def test_models_are_cached_per_name_and_eye():
    a = adapter.model_for(None, "left", "miller_demer")
    assert adapter.model_for("miller_demer", "left", "volkmann") is a
    assert a.eye == "left" and adapter.model_for(None, None, "miller_demer").eye == "right"
