"""POST /v1/recording: a small recording over HTTP (TestClient and a real uvicorn)."""

import httpx
import numpy as np
import pytest

from allocator.recording import Recording, process_recording
from service import examples

BODY = examples.RECORDING["saccade"]["value"]


def _library(body):
    t = np.asarray(body["times_s"], float)
    rec = Recording(times_s=t - t[0], rightward_deg=np.array([np.nan if x is None else x for x in body["rightward_deg"]]),
                    upward_deg=np.array([np.nan if x is None else x for x in body["upward_deg"]]), eye=body["eye"],
                    sample_rate_hz=1000.0, source={"name": "request"})
    return process_recording(rec, validate=False, margin_ms=body.get("margin_ms", 50.0))


def test_recording_matches_the_library(client):
    r = client.post("/v1/recording", json=BODY)
    assert r.status_code == 200, r.text
    d = r.json()
    lib = _library(BODY)
    for i, m in enumerate(lib.muscles):
        np.testing.assert_allclose(d["samples"][f"tension_{m}_N"], lib.tensions_N[:, i], rtol=1e-12)
    assert d["samples"]["status"] == list(lib.status)
    assert any("head-fixed" in a for a in d["manifest"]["assumptions"])


def test_missing_samples_are_null_and_split_segments(client):
    x = list(BODY["rightward_deg"]) * 3
    t = [round(0.001 * k, 3) for k in range(len(x))]
    x[100:110] = [None] * 10
    body = dict(BODY, times_s=t, rightward_deg=x, upward_deg=[0.0] * len(x), margin_ms=5.0)
    d = client.post("/v1/recording", json=body).json()
    assert len(d["segments"]) == 2
    assert d["samples"]["tension_LR_N"][100] is None and d["samples"]["excluded"][100] == "missing"
    assert d["samples"]["excluded"][97] == "margin"


@pytest.mark.parametrize(("body", "field"), [
    (dict(BODY, eye="middle"), "eye"),
    ({k: v for k, v in BODY.items() if k != "eye"}, "eye"),
    (dict(BODY, times_s=BODY["times_s"][:-1]), "rightward_deg"),
    (dict(BODY, filter={"window_ms": -1}), "filter.window_ms"),
    (dict(BODY, strategy="magic"), "strategy"),
    (dict(BODY, times_s=list(reversed(BODY["times_s"]))), "request"),
    # A blink of one value was a 500 (the reshape to [start, end] pairs failed first): found by tools.fuzz.
    (dict(BODY, blinks_s=[[999999999.0]]), "blinks_s[0]"),
    (dict(BODY, blinks_s=[[0.01, 0.02], [0.0, 1.0, 2.0]]), "blinks_s[1]"),
])
def test_bad_input_is_422_naming_the_field(client, body, field):
    r = client.post("/v1/recording", json=body)
    assert r.status_code == 422, r.text
    assert any(e["field"].startswith(field) for e in r.json()["detail"]), r.json()


def test_over_the_cost_budget_is_refused_before_running():
    from tests.service.conftest import make_client

    c = make_client(cost_budget_s=0.05)
    n = 2000
    body = dict(BODY, times_s=[0.001 * k for k in range(n)], rightward_deg=[0.0] * n, upward_deg=[0.0] * n)
    r = c.post("/v1/recording", json=body)
    assert r.status_code == 422 and r.json()["error"] == "over_cost_budget", r.text


def test_live_server_answers_a_recording(live_server):
    r = httpx.post(f"{live_server.url}/v1/recording", json=BODY, headers=live_server.headers, timeout=60.0)
    assert r.status_code == 200, r.text
    assert set(r.json()["samples"]["status"]) <= {"optimal", "unattainable"}


def test_per_sample_solves_are_priced_as_such():
    from service.costs import estimate

    n = 500
    body = dict(BODY, times_s=[0.001 * k for k in range(n)], rightward_deg=[0.0] * n, upward_deg=[0.0] * n)
    cheap = estimate("recording", body, batch_limit=10**6, budget_s=1e9).seconds
    dear = estimate("recording", dict(body, strategy="pseudo_inverse"), batch_limit=10**6, budget_s=1e9).seconds
    tonic = estimate("recording", dict(body, strategy="min_activation", physiology={"tonic_activation": 0.05}),
                     batch_limit=10**6, budget_s=1e9).seconds
    assert dear > 50 * cheap and tonic > 50 * cheap
    # nonnegative_qp takes each sample's own box in one batch (Strategy.row_boxes): a tonic floor costs no re-solve
    qp_tonic = estimate("recording", dict(body, physiology={"tonic_activation": 0.05}), batch_limit=10**6,
                        budget_s=1e9).seconds
    assert qp_tonic < 2 * cheap
    assert estimate("recording", dict(body, strategy="pseudo_inverse", physiology=False), batch_limit=10**6,
                    budget_s=1e9).seconds < 2 * cheap


def test_temporal_matches_the_library(client):
    """Each valid segment one sequence (allocate_sequence): the service's answer is the library's."""
    temporal = {"smoothing": 2.0, "rate_limit_N_per_s": 50.0}
    r = client.post("/v1/recording", json=dict(BODY, temporal=temporal, physiology=False))
    assert r.status_code == 200, r.text
    d = r.json()
    t = np.asarray(BODY["times_s"], float)
    rec = Recording(times_s=t - t[0], rightward_deg=np.array([np.nan if x is None else x for x in BODY["rightward_deg"]]),
                    upward_deg=np.array([np.nan if x is None else x for x in BODY["upward_deg"]]), eye=BODY["eye"],
                    sample_rate_hz=1000.0, source={"name": "request"})
    lib = process_recording(rec, validate=False, margin_ms=BODY.get("margin_ms", 50.0), physiology=False,
                            temporal=temporal)
    for i, m in enumerate(lib.muscles):
        np.testing.assert_allclose(d["samples"][f"tension_{m}_N"], lib.tensions_N[:, i], rtol=1e-12)
        assert d["samples"][f"limit_{m}"] == list(lib.limits[:, i])
    assert d["manifest"]["allocation"]["temporal"]["resolved"]["smoothing"] == 2.0


@pytest.mark.parametrize(("temporal", "field"), [
    ({"smothing": 1.0}, "temporal.smothing"),
    ({"smoothing": -1.0}, "temporal.smoothing"),
    ({"horizon": "future"}, "temporal.horizon"),
])
def test_bad_temporal_is_422_naming_the_field(client, temporal, field):
    r = client.post("/v1/recording", json=dict(BODY, temporal=temporal))
    assert r.status_code == 422, r.text
    assert any(e["field"].startswith(field) for e in r.json()["detail"]), r.json()


def test_temporal_cost_is_the_sequence_price():
    """A whole-horizon recording is priced by the temporal allocation's own declaration on top."""
    from allocator.recording import recording_cost
    from allocator.temporal import sequence_cost

    base = recording_cost(0.01, 1000, 5000, 6, "nonnegative_qp", True)
    whole = recording_cost(0.01, 1000, 5000, 6, "nonnegative_qp", True, {"horizon": "whole"})
    seq = sequence_cost(0.01, 1000, 5000, 6, "whole")
    assert whole[0] == pytest.approx(base[0] - 0.01 + seq[0]) and whole[1] == base[1] - 1000 + seq[1]
    # nonnegative_qp takes one box per row, min_activation re-solves the samples outside theirs; a tonic floor
    # with min_activation, and any bounds with a strategy that declares neither, are priced per sample
    tonic = {"tonic_activation": 0.05}
    assert recording_cost(0.01, 1000, 10, 6, "nonnegative_qp", tonic) == recording_cost(0.01, 1000, 10, 6, "nonnegative_qp", False)
    assert recording_cost(0.01, 1000, 10, 6, "min_activation", tonic)[0] > recording_cost(0.01, 1000, 10, 6, "min_activation", True)[0]
    assert recording_cost(0.01, 1000, 10, 6, "pseudo_inverse", True)[0] > recording_cost(0.01, 1000, 10, 6, "pseudo_inverse", False)[0]
