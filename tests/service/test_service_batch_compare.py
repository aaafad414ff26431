"""POST /v1/allocate/batch (one allocate_batch call, compact arrays) and POST /v1/compare."""

from __future__ import annotations

import numpy as np
import pytest

import allocator
from service.schemas.batch import BatchResponse
from service.schemas.compare import CompareResponse


@pytest.fixture()
def calls(monkeypatch, solves_in_this_process):
    """Count the library entry points the service calls."""
    seen = {"allocate": 0, "allocate_batch": 0, "rows": []}
    real_one, real_batch = allocator.allocate, allocator.allocate_batch

    def one(*a, **k):
        seen["allocate"] += 1
        return real_one(*a, **k)

    def batch(torques, **k):
        seen["allocate_batch"] += 1
        seen["rows"].append(len(torques))
        return real_batch(torques, **k)

    monkeypatch.setattr(allocator, "allocate", one)
    monkeypatch.setattr(allocator, "allocate_batch", batch)
    return seen


def test_batch_calls_allocate_batch_once_and_matches_single_rows(client, calls, rng):
    torques = rng.uniform(-3, 3, size=(40, 3)).round(6).tolist()
    gazes = [{"horizontal_deg": float(h), "vertical_deg": float(v)} for h, v in rng.uniform(-30, 30, size=(40, 2))]
    gazes[5] = None
    r = client.post("/v1/allocate/batch", json={"torques": torques, "gazes": gazes})
    assert r.status_code == 200, r.text
    assert calls == {"allocate": 0, "allocate_batch": 1, "rows": [40]}
    body = BatchResponse.model_validate(r.json())
    assert body.n == 40 and np.shape(body.tensions) == (40, 6) and np.shape(body.residual_torque) == (40, 3)
    for i in (0, 5, 39):
        single = client.post("/v1/allocate", json={"torque": torques[i], "gaze": gazes[i]}).json()
        assert body.forces[i] == pytest.approx([single["forces"][m] for m in body.muscles], abs=1e-9)
        assert body.status[i] == single["status"]
    assert body.status_counts == {"optimal": 40}
    assert body.active_count == [sum(f > 1e-9 for f in row) for row in body.forces]


def test_batch_mixed_gaze_forms_and_single_gaze(client):
    torques = [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    mixed = [{"rotation_vector_deg": [0.0, 0.0, 10.0]}, {"horizontal_deg": 10.0, "vertical_deg": 0.0}]
    a = client.post("/v1/allocate/batch", json={"torques": torques, "gazes": mixed}).json()
    # Listing's law: a pure horizontal gaze is a rotation about z, so both rows see the same G.
    lib = allocator.allocate_batch(torques, gazes=[{"horizontal_deg": 10.0, "vertical_deg": 0.0}] * 2)
    assert np.allclose(a["forces"], lib.forces, atol=1e-9)
    one = client.post("/v1/allocate/batch", json={"torques": torques, "gaze": mixed[1]}).json()
    assert np.allclose(one["forces"], lib.forces, atol=1e-9)


def test_compact_gazes_deg_equal_gaze_objects(client, calls, rng):
    torques = rng.uniform(-3, 3, size=(20, 3)).tolist()
    pairs = rng.uniform(-45, 45, size=(20, 2)).tolist()
    objects = [{"horizontal_deg": h, "vertical_deg": v} for h, v in pairs]
    a = client.post("/v1/allocate/batch", json={"torques": torques, "gazes_deg": pairs, "eye": "left"}).json()
    b = client.post("/v1/allocate/batch", json={"torques": torques, "gazes": objects, "eye": "left"}).json()
    assert np.allclose(a["forces"], b["forces"], atol=1e-12)
    lib = allocator.allocate_batch(torques, gazes=np.array(pairs), eye="left")
    assert np.allclose(a["tensions"], lib.tensions, atol=1e-12)
    assert calls["rows"] == [20, 20, 20]


def test_batch_with_strategy_options_and_unattainable_rows(client):
    r = client.post("/v1/allocate/batch", json={
        "torques": [[1.0, 0.0, 0.0], [400.0, 0.0, 0.0]], "strategy": "min_activation", "options": {"upper": 1.0},
    })
    body = BatchResponse.model_validate(r.json())
    assert body.strategy == "min_activation" and body.options == {"upper": 1.0}
    assert body.status == ["optimal", "unattainable"]
    assert body.residual_norm[1] > 300
    assert max(max(row) for row in body.forces) <= 1.0 + 1e-9


def test_batch_of_the_default_limit(client, calls):
    n = 100_000
    torques = np.random.default_rng(1).uniform(-2, 2, size=(n, 3)).tolist()
    r = client.post("/v1/allocate/batch", json={"torques": torques})
    assert r.status_code == 200, r.text[:300]
    body = r.json()
    assert body["n"] == n and len(body["tensions"]) == n
    assert calls["allocate_batch"] == 1 and calls["rows"] == [n]


def test_compare_defaults_to_every_strategy(client, calls):
    r = client.post("/v1/compare", json={"torques": [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]})
    body = CompareResponse.model_validate(r.json())
    from allocator.formulations import STRATEGIES

    assert [e.label for e in body.results] == list(STRATEGIES)
    assert "recruitment" in STRATEGIES and len(STRATEGIES) >= 4
    assert calls["allocate_batch"] == len(STRATEGIES) and calls["allocate"] == 0
    for entry in body.results:
        assert len(entry.allocations) == 2
        lib = allocator.allocate([1.0, 0.0, 0.0], strategy=entry.strategy)
        assert entry.allocations[0].forces == pytest.approx(lib.forces_by_muscle, abs=1e-9)
    pinv = body.results[0].allocations[0]
    assert pinv.status == "negative_tension"  # the unconstrained pseudo-inverse pushes


def test_compare_labels_options_and_gaze(client):
    r = client.post("/v1/compare", json={
        "torques": [[0.0, 1.0, 0.0]],
        "gaze": {"horizontal_deg": 0.0, "vertical_deg": 20.0},
        "eye": "left",
        "strategies": [
            {"strategy": "nonnegative_qp"},
            {"strategy": "nonnegative_qp", "options": {"backend": "daqp"}},
            {"strategy": "pseudo_inverse", "options": {"group": "extorsion"}, "label": "table 4"},
        ],
    })
    body = CompareResponse.model_validate(r.json())
    assert [e.label for e in body.results] == ["nonnegative_qp#1", "nonnegative_qp#2", "table 4"]
    assert body.eye == "left"
    a, b = body.results[0].allocations[0], body.results[1].allocations[0]
    assert b.backend == "daqp"
    assert list(a.forces.values()) == pytest.approx(list(b.forces.values()), abs=1e-6)
    assert body.results[2].allocations[0].gaze.model_dump() == {"horizontal_deg": 0.0, "vertical_deg": 20.0}


def test_compare_rejects_duplicate_labels_and_bad_entries(client):
    r = client.post("/v1/compare", json={"torques": [[1, 0, 0]], "strategies": [
        {"strategy": "nonnegative_qp", "label": "x"}, {"strategy": "min_activation", "label": "x"}]})
    assert r.status_code == 422 and "used twice" in r.json()["message"]
    r = client.post("/v1/compare", json={"torques": [[1, 0, 0]], "strategies": [{"options": {}}]})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "strategies[0].strategy"
    r = client.post("/v1/compare", json={"torques": [[1, 0, 0]], "strategies": [
        {"strategy": "min_activation", "options": {"redistribute": True}}]})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "strategies[0].options.redistribute"
    r = client.post("/v1/compare", json={"torques": [[1, 0, 0]] * 17})
    assert r.status_code == 422 and "at most 16" in r.json()["message"]


def test_a_duplicated_compare_label_is_named_in_the_message(client):
    r = client.post("/v1/compare", json={"torques": [[1, 0, 0]], "strategies": [
        {"strategy": "pseudo_inverse", "label": "a"}, {"strategy": "nonnegative_qp", "label": "a"}]})
    assert r.status_code == 422
    assert "label 'a' is used twice" in r.json()["message"] and "{" not in r.json()["message"]
