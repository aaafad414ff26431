"""POST /v1/hold: gaze holding over HTTP (in-process TestClient)."""

import numpy as np
import pytest

from allocator.dynamics import hold


GAZE = {"horizontal_deg": 20.0, "vertical_deg": 10.0}


def test_hold_matches_the_library(client):
    r = client.post("/v1/hold", json={"gaze": GAZE})
    assert r.status_code == 200, r.text
    d = r.json()
    lib = hold(GAZE)
    assert d["status"] == lib.status == "optimal"
    assert np.allclose([d["tensions"][m] for m in d["muscles"]], lib.tensions)
    assert np.allclose(d["torque"], lib.torque)
    assert d["physiology"]["family"] == "thelen2003" and d["tissue"]["elastic_n_mm_per_rad"] == 2.225
    assert d["allocation"]["strategy"] == "nonnegative_qp"


def test_switches_and_strategies(client):
    body = {"gaze": GAZE, "physiology": False, "tissue": "collins1981", "strategy": "pseudo_inverse",
            "options": {"group": "adduction"}}
    d = client.post("/v1/hold", json=body).json()
    assert d["physiology"] is None and d["fiber_length_norm"]["LR"] is None
    assert d["tissue"]["elastic_n_mm_per_rad"] == pytest.approx(9.80665e-3 * 11.99 * 180 / np.pi)
    assert d["allocation"]["options"] == {"group": "adduction"}
    assert d["status"] in ("optimal", "negative_tension", "unattainable")
    d = client.post("/v1/hold", json={"gaze": GAZE, "physiology": {"passive": False}, "tissue": {"elastic_n_mm_per_rad": 0}}).json()
    assert all(v == 0 for v in d["tensions"].values())


@pytest.mark.parametrize(("body", "field"), [
    ({"gaze": GAZE, "physiology": {"gamma": 1}}, "physiology.gamma"),
    ({"gaze": GAZE, "physiology": {"passive_shape": 50}}, "physiology.passive_shape"),
    ({"gaze": GAZE, "tissue": "jelly"}, "tissue"),
    ({"gaze": GAZE, "tissue": {"viscous_n_mm_s_per_rad": 1}}, "tissue.viscous_n_mm_s_per_rad"),
    ({"gaze": {"horizontal_deg": 70, "vertical_deg": 0}}, "gaze.horizontal_deg"),
    ({"physiology": True}, "gaze"),
    ({"gaze": GAZE, "strategy": "magic"}, "strategy"),
])
def test_bad_input_is_422_naming_the_field(client, body, field):
    r = client.post("/v1/hold", json=body)
    assert r.status_code == 422
    assert any(e["field"] == field for e in r.json()["detail"]), r.json()


def test_unholdable_gaze_is_a_result(client):
    r = client.post("/v1/hold", json={"gaze": GAZE, "tissue": {"elastic_n_mm_per_rad": 100}, "options": {"upper": 0.01}})
    assert r.status_code == 200
    assert r.json()["status"] == "unattainable" and r.json()["residual_norm"] > 1


def test_tonic_floor_and_physiology_ranges_over_http(client):
    from allocator import EyeModel

    r = client.post("/v1/hold", json={"gaze": GAZE, "physiology": {"tonic_activation": "collins1975"}})
    assert r.status_code == 200, r.text
    d = r.json()
    lib = hold(GAZE, physiology={"tonic_activation": "collins1975"})
    assert d["tensions"] == pytest.approx(dict(zip(lib.muscles, lib.tensions.tolist())), abs=1e-12)
    assert d["physiology_flags"] == [] and d["upper_source"].startswith("min(model 'miller_demer'")
    inline = EyeModel.default().to_dict()
    inline.pop("sources")
    for m in inline["muscles"]:
        m["optimal_fiber_length_mm"] = 0.5
    r = client.post("/v1/hold", json={"gaze": GAZE, "model": {**inline, "name": "tiny_fibres"}})
    assert r.status_code == 422, r.text
    assert "optimal_fiber_length_mm" in r.json()["message"] and "10–100 mm" in r.json()["message"]
    assert client.get("/healthz").status_code == 200
