"""allocator.compare: per-request rows equal allocate() row by row, the summary follows from the rows,
suites, strategy specs, and the Dask run equals the in-process run."""

import json
from collections import Counter

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import allocator
from allocator import OptionError, UnknownStrategyError, allocate
from allocator.geometry import gaze_rotations
from allocator.comparison import (
    Comparison,
    RequestSet,
    gaze_grid_requests,
    parse_strategies,
    primitive_requests,
    random_requests,
)
from allocator.comparison.dask_runner import parse_dask_spec
from allocator.comparison.table import TIMING_COLUMNS

SPECS = ["pseudo_inverse", "pseudo_inverse:group=depression", "pseudo_inverse:redistribute=true",
         "nonnegative_qp", "nonnegative_qp:backend=osqp", "min_activation"]


def assert_rows_match_allocate(c: Comparison):
    """Every per-request row equals a single allocate() call with the same strategy, options and gaze —
    to the solvers' certified accuracy: a vectorised engine may take another path to the same optimum
    for a row in another batch, within the core's torque tolerance 1e-9·(1 + ‖T‖) N·mm."""
    N = len(c.requests)
    for k, spec in enumerate(c.strategies):
        for i in range(N):
            j = k * N + i
            assert c.rows["request"][j] == i and c.rows["strategy"][j] == spec.label
            h, v = c.requests.gaze_array[i]
            gaze = None if c.requests.gazes is None else {"horizontal_deg": h, "vertical_deg": v}
            r = allocate(c.requests.torques[i], strategy=spec.name, model=c.model, gaze=gaze, **spec.options)
            tol = 1e-8 * (1 + np.linalg.norm(r.torque))
            assert c.rows["status"][j] == r.status, (spec.label, i)
            np.testing.assert_allclose([c.rows[f"tension_{m}"][j] for m in c.muscles], r.tensions, rtol=0, atol=tol)
            np.testing.assert_allclose([c.rows[f"residual_{a}"][j] for a in "xyz"], r.residual, rtol=0, atol=tol)
            assert c.rows["residual_norm"][j] == pytest.approx(r.residual_norm, rel=0, abs=tol)
            assert c.rows["active_count"][j] == len(r.active)
            assert c.rows["negative_count"][j] == len(r.negative)
            assert c.rows["effort"][j] == pytest.approx(float(r.forces @ r.forces), rel=0, abs=tol)
            assert c.rows["internal_load"][j] == pytest.approx(r.internal_load, rel=0, abs=tol)
            assert c.rows["max_tension"][j] == pytest.approx(r.tensions.max(), rel=0, abs=tol)
            assert json.loads(c.rows["strategy_options"][j]) == spec.options


@pytest.fixture(scope="module")
def primitives():
    return allocator.compare(primitive_requests(2.0), SPECS)


def test_primitive_rows_equal_allocate(primitives):
    assert isinstance(primitives, Comparison) and len(primitives) == 6 * len(SPECS)
    assert_rows_match_allocate(primitives)
    assert list(primitives.rows["label"][:6]) == list(allocator.GROUPS)


def test_rows_with_gazes_and_unattainable_requests_equal_allocate(model):
    grid = gaze_grid_requests(20.0, 20.0, stiffness=8.0)  # 9 gazes
    req = random_requests(12, seed=4, outside_fraction=0.5)
    mixed = RequestSet(np.vstack([grid.torques, req.torques]),
                       np.vstack([grid.gazes, np.tile([10.0, -5.0], (12, 1))]), grid.labels + req.labels)
    c = allocator.compare(mixed, ["pseudo_inverse", "nonnegative_qp", "min_activation"], model=model)
    assert_rows_match_allocate(c)


def test_summary_follows_from_rows(model):
    req = random_requests(80, seed=9, outside_fraction=0.25, model=model)
    c = allocator.compare(req, ["pseudo_inverse", "nonnegative_qp", "min_activation"], model=model, timing_repeats=2)
    outside = np.array([lab == "outside" for lab in req.labels])
    assert outside.sum() == 20
    np.testing.assert_array_equal(~c.attainable, outside)
    qp = c.rows_for("nonnegative_qp")
    # The bounded QP is unattainable exactly outside the set, where its residual is the distance to it.
    np.testing.assert_array_equal(qp["status"] == "unattainable", outside)
    np.testing.assert_allclose(qp["residual_norm"][outside], -c.margin[outside], rtol=1e-9)
    s = {k: v for k, v in c.summary.items()}
    for i, lab in enumerate(c.labels):
        r = c.rows_for(lab)
        assert s["strategy"][i] == lab and s["requests"][i] == 80
        assert s["residual_mean"][i] == pytest.approx(r["residual_norm"].mean())
        assert s["residual_max"][i] == pytest.approx(r["residual_norm"].max())
        assert s["frac_unattainable"][i] == pytest.approx(np.mean(r["status"] == "unattainable"))
        assert s["frac_negative"][i] == pytest.approx(np.mean(r["negative_count"] > 0))
        assert s["effort_mean"][i] == pytest.approx(r["effort"].mean())
        assert s["max_tension"][i] == pytest.approx(r["max_tension"].max())
        assert s["active_mean"][i] == pytest.approx(r["active_count"].mean())
        assert s["internal_load_mean"][i] == pytest.approx(r["internal_load"].mean())
        assert 0 < s["us_per_request_p50"][i] <= s["us_per_request_p99"][i]
        assert len(c.timings["strategies"][lab]["calls_s"][0]) == 2  # timing_repeats
    assert s["frac_unattainable"][1] == pytest.approx(0.25) and s["frac_negative"][1] == 0
    assert s["frac_negative"][0] > 0.9  # the plain pseudo-inverse pushes with some muscle almost always
    md = c.summary_markdown()
    assert md.count("\n| `") == 3 and "outside the attainable set" in md


def test_suites():
    p = primitive_requests(3.0)
    np.testing.assert_allclose(p.torques[allocator.GROUPS.index("adduction")], [0, 0, 3.0])
    np.testing.assert_allclose(p.torques[allocator.GROUPS.index("depression")], [-3.0, 0, 0])
    left = primitive_requests(3.0, eye="left")
    np.testing.assert_allclose(left.torques, p.torques * [1, -1, -1])
    a, b, c = random_requests(200, seed=1), random_requests(200, seed=1), random_requests(200, seed=2)
    np.testing.assert_array_equal(a.torques, b.torques)
    assert not np.array_equal(a.torques, c.torques)
    assert Counter(a.labels) == {"inside": 180, "outside": 20}
    assert a.source["params"]["seed"] == 1
    g = gaze_grid_requests()
    assert len(g) == 13 * 13 and g.gazes.min() == -30 and g.gazes.max() == 30
    R, _ = gaze_rotations(g.gazes)
    np.testing.assert_allclose(g.torques, 2.225 * Rotation.from_matrix(R).as_rotvec())
    np.testing.assert_allclose(g.torques[:, 1], 0.0, atol=1e-12)  # Listing's law: no torsion to hold
    k = int(np.flatnonzero((g.gazes == [20.0, 0.0]).all(axis=1))[0])
    assert g.torques[k, 2] == pytest.approx(2.225 * np.radians(20.0))  # adducted eye: +z (adduction) torque
    with pytest.raises(OptionError, match="outside_fraction"):
        random_requests(10, outside_fraction=1.5)
    with pytest.raises(OptionError, match="step_deg"):
        gaze_grid_requests(step_deg=0)


def test_strategy_specs_are_checked_before_running(model):
    specs = parse_strategies(["nonnegative_qp", "nonnegative_qp:backend=osqp", ("pseudo_inverse", {"group": "elevation"})], model)
    assert [s.label for s in specs] == ["nonnegative_qp", "nonnegative_qp:backend=osqp", "pseudo_inverse:group=elevation"]
    assert specs[1].options == {"backend": "osqp"}
    with pytest.raises(OptionError, match="duplicate"):
        parse_strategies(["min_activation", "min_activation"], model)
    with pytest.raises(UnknownStrategyError) as e:
        allocator.compare(np.ones((2, 3)), ["nonnegative_qp", "fastest"])
    assert e.value.field == "strategies[1]" and "min_activation" in e.value.choices
    with pytest.raises(OptionError, match=r"strategies\[0\].*options\.speed"):
        allocator.compare(np.ones((2, 3)), ["nonnegative_qp:speed=3"])
    with pytest.raises(OptionError, match="timing_repeats"):
        allocator.compare(np.ones((2, 3)), ["nonnegative_qp"], timing_repeats=0)


def test_dask_spec_parsing():
    assert parse_dask_spec("local:2") == ("local", 2)
    assert parse_dask_spec("tcp://127.0.0.1:8786") == ("address", "tcp://127.0.0.1:8786")
    for bad in ("local:0", "local:two", "http://x:1", "tcp://host", ""):
        with pytest.raises(OptionError) as e:
            parse_dask_spec(bad)
        assert e.value.field == "dask" and "tcp://HOST:PORT" in e.value.choices


def _same_numbers(a: Comparison, b: Comparison):
    assert a.rows.keys() == b.rows.keys()
    for k in a.rows:
        if k not in TIMING_COLUMNS:
            np.testing.assert_array_equal(a.rows[k], b.rows[k], err_msg=k)
    for k in a.summary:
        if k not in TIMING_COLUMNS:
            np.testing.assert_array_equal(a.summary[k], b.summary[k], err_msg=k)


def test_dask_local_cluster_equals_in_process_run(model):
    from distributed import Client, LocalCluster

    req = random_requests(90, seed=6, outside_fraction=0.2, model=model)
    specs = ["pseudo_inverse:redistribute=true", "nonnegative_qp", "min_activation"]
    local1 = allocator.compare(req, specs, model=model)
    local3 = allocator.compare(req, specs, model=model, partitions=3)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        seen = []
        dask1 = allocator.compare(req, specs, model=model, dask=client)
        dask3 = allocator.compare(req, specs, model=model, dask=client, partitions=3,
                                  progress=lambda d, t, w: seen.append((d, t)))
    assert dask1.execution["engine"] == "dask" and dask1.execution["workers"] == 2
    assert dask3.execution["partitions"] == 3 and local1.execution["engine"] == "in-process"
    # Once when the calls start, then after each of the strategies × partitions calls.
    assert seen[0] == (0, 9) and seen[-1] == (9, 9) and len(seen) == 10
    _same_numbers(local1, dask1)
    _same_numbers(local3, dask3)


@pytest.mark.parametrize("options", [{"group": "depression"}, {"muscles_off": ["SO", "IR"], "redistribute": True},
                                     {"weights": {"SO": 2.0}, "upper": 1.2}, {"backend": "osqp", "tolerance": 1e-8}])
def test_formatted_specs_parse_back(options):
    from allocator.problem import parse_strategy_spec
    from allocator.comparison import format_strategy_spec

    assert parse_strategy_spec(format_strategy_spec("x", options)) == ("x", options)
