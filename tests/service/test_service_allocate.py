"""POST /v1/allocate through TestClient: every strategy, gaze form and option family, against the library."""

from __future__ import annotations

import numpy as np
import pytest

import allocator
from service.schemas.allocate import AllocationResponse

MUSCLES = ["LR", "MR", "SR", "IR", "SO", "IO"]


def post(client, body):
    r = client.post("/v1/allocate", json=body)
    assert r.status_code == 200, r.text
    AllocationResponse.model_validate(r.json())
    return r.json()


def test_default_strategy_matches_library(client):
    body = post(client, {"torque": [1.0, 0.5, -2.0]})
    lib = allocator.allocate([1.0, 0.5, -2.0])
    assert body["strategy"] == "nonnegative_qp"
    assert body["muscles"] == MUSCLES
    assert body["forces"] == pytest.approx(lib.forces_by_muscle, abs=1e-12)
    assert body["tensions"] == pytest.approx(lib.tensions_by_muscle, abs=1e-12)
    assert body["residual_torque"] == pytest.approx(lib.residual.tolist(), abs=1e-12)
    assert body["status"] == "optimal"
    assert body["solve_time_s"] >= 0 and "solve_time_ms" not in body
    # tensions are λ-scaled forces, keyed by name
    lam = dict(zip(MUSCLES, allocator.EyeModel.default().lam))
    for m in MUSCLES:
        assert body["tensions"][m] == pytest.approx(lam[m] * body["forces"][m])


@pytest.mark.parametrize(
    "gaze",
    [
        {"horizontal_deg": 20.0, "vertical_deg": -10.0},
        {"rotation_vector_deg": [0.0, 0.0, 15.0]},
        {"matrix": [[np.cos(0.2), -np.sin(0.2), 0.0], [np.sin(0.2), np.cos(0.2), 0.0], [0.0, 0.0, 1.0]]},
    ],
)
def test_gaze_forms_match_library(client, gaze):
    body = post(client, {"torque": [0.0, 0.0, 1.0], "gaze": gaze})
    lib = allocator.allocate([0.0, 0.0, 1.0], gaze=gaze)
    assert body["forces"] == pytest.approx(lib.forces_by_muscle, abs=1e-12)
    assert body["gaze"] is not None


def test_left_eye_and_other_model(client):
    body = post(client, {"torque": [1.0, 0.0, 0.0], "eye": "left", "model": "volkmann"})
    lib = allocator.allocate([1.0, 0.0, 0.0], model="volkmann", eye="left")
    assert (body["eye"], body["model"]) == ("left", "volkmann")
    assert body["forces"] == pytest.approx(lib.forces_by_muscle, abs=1e-12)


def test_pseudo_inverse_options_by_muscle_name(client):
    opts = {"muscles_off": ["SO"], "epsilon": {"IO": 0.01}, "A": [{"SR": 1.0, "IR": -1.0}], "alpha": [0.0]}
    body = post(client, {"torque": [1.0, 0.0, 0.0], "strategy": "pseudo_inverse", "options": opts})
    lib = allocator.allocate([1.0, 0.0, 0.0], strategy="pseudo_inverse", **opts)
    assert body["forces"] == pytest.approx(lib.forces_by_muscle, abs=1e-12)
    assert body["forces"]["SO"] == pytest.approx(0.0, abs=1e-12)
    assert body["forces"]["SR"] == pytest.approx(body["forces"]["IR"], abs=1e-12)
    assert body["options"] == opts  # echoed as given


def test_negative_tension_is_reported_not_clipped(client):
    body = post(client, {"torque": [1.0, 0.0, 0.0], "strategy": "pseudo_inverse"})
    assert body["status"] == "negative_tension"
    assert body["negative"], body
    assert all(body["forces"][m] < 0 for m in body["negative"])


def test_redistribute_lists_switched_off_muscles(client):
    body = post(client, {"torque": [1.0, 0.0, 0.0], "strategy": "pseudo_inverse", "options": {"redistribute": True}})
    assert body["switched_off"]
    assert body["status"] == "optimal"


def test_min_activation_with_all_sets(client):
    body = post(client, {"torque": [1.0, 2.0, 3.0], "strategy": "min_activation",
                         "options": {"all_sets": True, "method": "milp"}})
    assert body["minimal_sets"] and all(len(s) == len(body["active"]) for s in body["minimal_sets"])
    assert sorted(body["active"]) in [sorted(s) for s in body["minimal_sets"]]


@pytest.mark.parametrize("backend", ["osqp", "clarabel"])
def test_backend_option(client, backend):
    body = post(client, {"torque": [0.5, 0.0, 0.5], "options": {"backend": backend}})
    ref = post(client, {"torque": [0.5, 0.0, 0.5]})
    assert body["backend"] == backend
    assert list(body["forces"].values()) == pytest.approx(list(ref["forces"].values()), abs=1e-6)


def test_bounds_weights_axis_weights(client):
    opts = {"upper": {"SR": 0.02}, "weights": {"IO": 3.0}, "axis_weights": {"x": 2.0}, "lower": 0.001}
    body = post(client, {"torque": [1.0, 0.0, 0.0], "options": opts})
    assert body["forces"]["SR"] <= 0.02 + 1e-9
    assert min(body["forces"].values()) >= 0.001 - 1e-9
    lib = allocator.allocate([1.0, 0.0, 0.0], **opts)
    assert body["forces"] == pytest.approx(lib.forces_by_muscle, abs=1e-12)


def test_unattainable_torque_is_200_with_residual(client):
    body = post(client, {"torque": [500.0, 0.0, 0.0]})
    assert body["status"] == "unattainable"
    assert body["residual_norm"] > 400.0
    assert np.allclose(np.add(body["produced_torque"], body["residual_torque"]), [500.0, 0.0, 0.0])
    assert max(body["forces"].values()) <= 1.471 + 1e-9  # bounds hold: the residual carries the rest


@pytest.mark.parametrize("method", ["enumerate", "milp"])
def test_zero_torque_needs_no_muscle(client, method):
    # Found by schemathesis: the MILP search used to fail (IndexError, a 500) when the minimal
    # muscle set is empty.
    body = post(client, {"torque": [0.0, 0.0, 0.0], "strategy": "min_activation",
                         "options": {"method": method, "all_sets": True}})
    assert body["status"] == "optimal" and body["active"] == []
    assert body["minimal_sets"] == [[]]
