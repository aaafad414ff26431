"""The small-problem fast path (``allocator._small``) returns what the batched engine returns.

For seeded sets — attainable and unattainable torques, zero torques, pinned bounds, nonzero lower
bounds, weights, the left eye, explicit rotation matrices — every request is answered both by
``allocate`` (the fast path when it applies) and by ``allocate_batch`` on the whole set (the batched
engine, one G per row), and by the batched engine on that request alone (one shared G). Forces and
every diagnostic must agree to 1e-12, statuses, bound labels, active sets and backends exactly. The
fast path must actually answer the easy rows (else the comparison would test nothing), and rows it
declines must still be answered (by the batched engine). No timing here: see ``benchmarks/``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from allocator import EyeModel, allocate, allocate_batch
from allocator import _api, _small

UPPER = 1.471
FLOAT_FIELDS = ("residual_norm", "internal_load", "co_contraction", "co_contraction_index", "objective", "tolerance")
ARRAY_FIELDS = ("forces", "tensions", "torque", "produced_torque", "residual", "null_space_forces")
EXACT_FIELDS = ("muscles", "status", "active", "negative", "bound", "backend", "strategy", "options", "model", "eye",
                "wrap", "gaze", "switched_off")


def _assert_same(fast, batch, where: str) -> None:
    # Forces (N) to 1e-12 absolute; torques (N·mm) to 1e-12 × (1 + ‖T‖) and scalar diagnostics of
    # ~10 N·mm (co-contraction) to 1e-12 relative as well: rounding of sums over the muscles.
    for f in ARRAY_FIELDS:
        atol = 1e-12 * (1.0 + float(np.linalg.norm(batch.torque))) if f in ("torque", "produced_torque", "residual") else 1e-12
        np.testing.assert_allclose(getattr(fast, f), getattr(batch, f), atol=atol, rtol=0, err_msg=f"{where}: {f}")
    tscale = 1.0 + float(np.linalg.norm(batch.torque))
    for f in FLOAT_FIELDS:
        atol = 1e-12 * tscale if f == "residual_norm" else 1e-12
        assert math.isclose(getattr(fast, f), getattr(batch, f), abs_tol=atol, rel_tol=1e-12), (where, f)
    for f in EXACT_FIELDS:
        assert getattr(fast, f) == getattr(batch, f), (where, f, getattr(fast, f), getattr(batch, f))
    a, b = fast.certificate, batch.certificate
    assert (math.isnan(a) and math.isnan(b)) or math.isclose(a, b, abs_tol=1e-12, rel_tol=0), (where, a, b)
    sa = None if fast.minimal_sets is None else sorted(fast.minimal_sets)
    sb = None if batch.minimal_sets is None else sorted(batch.minimal_sets)
    assert sa == sb, (where, sa, sb)


def _requests(model: EyeModel, seed: int, N: int = 60):
    """Gazes within ±35°; torques: attainable (G F), 15 % unattainable, a few zero, some tiny."""
    rng = np.random.default_rng(seed)
    gz = rng.uniform(-35.0, 35.0, size=(N, 2))
    G = model.moment_matrix(gz)
    F = rng.uniform(0.0, UPPER, size=(N, 6)) * (rng.uniform(size=(N, 6)) < 0.7)
    T = np.einsum("Nik,Nk->Ni", G, F)
    out = rng.uniform(size=N) < 0.15
    d = rng.normal(size=(N, 3))
    T[out] = d[out] / np.linalg.norm(d[out], axis=1, keepdims=True) * rng.uniform(60, 150, size=(out.sum(), 1))
    T[3] = 0.0
    T[7] *= 1e-6
    return T, gz


CASES = [
    ("nonnegative_qp", {}),
    ("nonnegative_qp", {"weights": {"SO": 2.0, "IO": 0.5}, "axis_weights": [1.0, 2.0, 1.0]}),
    ("nonnegative_qp", {"lower": {"LR": 0.3, "SO": 0.3}, "upper": {"SO": 0.3}}),  # SO pinned at 0.3 N
    ("nonnegative_qp", {"lower": 0.05, "tolerance": 1e-10}),
    ("pseudo_inverse", {}),
    ("pseudo_inverse", {"muscles_off": ["SO"], "epsilon": {"LR": 0.2, "MR": 0.1}}),
    ("pseudo_inverse", {"group": "adduction"}),
    ("pseudo_inverse", {"redistribute": True}),  # declined by the fast path: the batched path answers
    ("min_activation", {}),
    ("min_activation", {"all_sets": True}),
    ("min_activation", {"upper": 0.8, "lower": {"IO": 0.2}}),
]


@pytest.mark.parametrize("eye", ["right", "left"])
@pytest.mark.parametrize("strategy,options", CASES, ids=[f"{s}-{k}" for k, (s, _) in enumerate(CASES)])
def test_fast_path_equals_batched_engine(model, strategy, options, eye):
    m = model if eye == "right" else model.mirrored()
    T, gz = _requests(m, 1200 + len(str(options)) + (eye == "left"))
    batch = allocate_batch(T, strategy=strategy, gazes=gz, model=m, **options)
    strat, _, scalars = _api._resolved(strategy, options, m)
    taken = 0
    for i in range(len(T)):
        gaze = {"horizontal_deg": float(gz[i, 0]), "vertical_deg": float(gz[i, 1])}
        fast = _small.allocate_one(strat, scalars, m, tuple(T[i].tolist()), gaze)
        taken += fast is not None
        public = allocate(T[i].tolist(), strategy=strategy, gaze=gaze, model=m, **options)
        alone = allocate_batch(T[i][None], strategy=strategy, gazes=gaze, model=m, **options).row(0)
        if fast is not None:
            _assert_same(fast, batch.row(i), f"{strategy} {options} {eye} row {i} fast vs batch")
            _assert_same(public, fast, f"{strategy} {options} {eye} row {i} allocate vs fast")
        # A row the fast path declines is answered by the batched engine on that one request.
        _assert_same(public, alone, f"{strategy} {options} {eye} row {i} allocate vs shared-G batch")
    if "redistribute" in options:
        assert taken == 0
    else:
        # The easy rows (attainable, most of the set) must go through the fast path.
        attainable = int((batch.status != "unattainable").sum())
        assert taken >= 0.6 * attainable, (taken, attainable)


def test_fast_path_declines_unattainable_and_hard_rows(model):
    strat, _, scalars = _api._resolved("nonnegative_qp", {}, model)
    far = (0.0, 0.0, 500.0)  # far outside the attainable set
    assert _small.allocate_one(strat, scalars, model, far, None) is None
    r = allocate(list(far), model=model)
    assert r.status == "unattainable" and r.residual_norm > 1.0
    strat_o, _, scalars_o = _api._resolved("nonnegative_qp", {"backend": "daqp"}, model)
    assert _small.allocate_one(strat_o, scalars_o, model, (1.0, 0.0, 0.0), None) is None


def test_rotation_matrix_gaze_and_rotation_vector(model):
    rng = np.random.default_rng(5)
    T = rng.normal(size=3) * 3
    R = model.paths({"horizontal_deg": 12.0, "vertical_deg": -7.0})._R[0]
    g = {"matrix": R.tolist()}
    fast = allocate(T.tolist(), gaze=g, model=model)
    batch = allocate_batch(T[None], gazes=[g], model=model).row(0)
    _assert_same(fast, batch, "matrix gaze")
    rv = {"rotation_vector_deg": [3.0, 0.0, -8.0]}
    _assert_same(allocate(T.tolist(), gaze=rv), allocate_batch(T[None], gazes=[rv]).row(0), "rotation vector")


def test_bad_inputs_still_raise_typed_errors(model):
    from allocator import GazeError, OptionError, TorqueError

    with pytest.raises(TorqueError):
        allocate([1.0, float("nan"), 0.0])
    with pytest.raises(GazeError):
        allocate([1.0, 0.0, 0.0], gaze={"horizontal_deg": 95.0})
    with pytest.raises(GazeError):
        allocate([1.0, 0.0, 0.0], gaze={"horizontal_deg": float("nan")})
    with pytest.raises(OptionError):
        allocate([1.0, 0.0, 0.0], lower=-1.0)
    with pytest.raises(OptionError):  # raised again: errors are not cached
        allocate([1.0, 0.0, 0.0], lower=-1.0)


def test_options_cache_is_keyed_by_value_and_type(model):
    opts = {"upper": [1.0] * 6}
    a = allocate([0.0, 0.0, 5.0], model=model, **opts)
    opts["upper"][0] = 0.5  # the caller's list mutated after the call: a new key, new resolution
    b = allocate([0.0, 0.0, 5.0], model=model, **opts)
    assert a.options["upper"][0] == 1.0 and b.options["upper"][0] == 0.5
    c = allocate([0.0, 0.0, 5.0], model=model, upper=1)
    d = allocate([0.0, 0.0, 5.0], model=model, upper=1.0)
    assert type(c.options["upper"]) is int and type(d.options["upper"]) is float


BATCH_FIELDS = ("forces", "tensions", "torque", "produced_torque", "residual", "null_space_forces", "residual_norm",
                "internal_load", "co_contraction", "co_contraction_index", "objective", "lower", "upper")


@pytest.mark.parametrize("strategy,options", [CASES[0], CASES[2], CASES[4], CASES[5], CASES[9]],
                         ids=["nnqp", "nnqp-pinned", "pinv", "pinv-off-eps", "minact-sets"])
@pytest.mark.parametrize("form", ["array", "mappings", "shared", "none"])
def test_small_batches_equal_batched_engine(model, monkeypatch, strategy, options, form):
    """allocate_batch with at most SMALL_BATCH rows (fast path per row, assembled) equals the batched
    engine on the same batch (SMALL_BATCH = 0 forces it), every field."""
    T, gz = _requests(model, 77, N=40)
    strat, resolved, scalars = _api._resolved(strategy, options, model)
    shared = {"horizontal_deg": 10.0, "vertical_deg": -4.0}
    # Rows the fast path answers (at every gaze form used below), at most 8 of them.
    keep = [i for i in range(len(T)) if all(
        _small.allocate_one(strat, scalars, model, tuple(T[i].tolist()), g) is not None
        for g in ({"horizontal_deg": float(gz[i, 0]), "vertical_deg": float(gz[i, 1])}, shared, None))][:8]
    assert len(keep) >= 3
    T, gz = T[keep], gz[keep]
    gazes = {"array": gz, "mappings": [{"horizontal_deg": h, "vertical_deg": v} for h, v in gz.tolist()],
             "shared": shared, "none": None}[form]
    assert _api._small_batch(strat, resolved, scalars, model, T, gazes) is not None  # the fast path answers
    fast = allocate_batch(T, strategy=strategy, gazes=gazes, model=model, **options)
    monkeypatch.setattr(_api, "SMALL_BATCH", 0)
    ref = allocate_batch(T, strategy=strategy, gazes=gazes, model=model, **options)
    for f in BATCH_FIELDS:
        np.testing.assert_allclose(getattr(fast, f), getattr(ref, f), atol=1e-12 * (1 + np.abs(T).max()), rtol=1e-12,
                                   err_msg=f)
    for f in ("status", "active", "bound_code", "negative", "backend"):
        np.testing.assert_array_equal(getattr(fast, f), getattr(ref, f), err_msg=f)
    np.testing.assert_array_equal(np.isnan(fast.certificate), np.isnan(ref.certificate))
    np.testing.assert_allclose(np.nan_to_num(fast.certificate), np.nan_to_num(ref.certificate), atol=1e-12)
    for f in ("muscles", "strategy", "options", "model", "eye", "wrap", "tolerance", "n_reference"):
        assert getattr(fast, f) == getattr(ref, f), f
    assert (fast.switched_off is None) == (ref.switched_off is None)
    assert fast.extra.keys() == ref.extra.keys()
    for k in ref.extra:
        np.testing.assert_allclose(fast.extra[k], ref.extra[k], atol=1e-12)
    assert [fast.row(i).gaze for i in range(len(T))] == [ref.row(i).gaze for i in range(len(T))]
    if ref.minimal_sets is not None:
        assert [sorted(s) for s in fast.minimal_sets] == [sorted(s) for s in ref.minimal_sets]
    else:
        assert fast.minimal_sets is None


def test_third_party_backend_resolution_is_not_cached(model, monkeypatch):
    """Whether a backend is installed is checked on every call (its resolution is not cached)."""
    import allocator.formulations._qp_backends as qb
    from allocator import UnknownBackendError

    allocate([1.0, 0.0, 0.0], model=model, backend="osqp")
    default = qb._backend("dual_newton")
    monkeypatch.setattr(qb, "_backend", lambda name: default if name == "dual_newton" else None)  # osqp gone
    with pytest.raises(UnknownBackendError):
        allocate([1.0, 0.0, 0.0], model=model, backend="osqp")


@pytest.mark.parametrize("strategy", ["nonnegative_qp", "pseudo_inverse", "min_activation"])
def test_fast_path_equals_engine_on_every_wrap_mode(strategy):
    """A model whose wrap mode the fast path has no formulas for (UPAT's opensim_sphere) must still get
    the engine's answer from allocate() (a merge once let the fast path use virtual-globe G there)."""
    from allocator import EyeModel, allocate_batch

    rng = np.random.default_rng(15)
    for name in ("upat", "miller_demer"):
        m = EyeModel.named(name)
        T = rng.uniform(-3, 3, size=(24, 3))
        hv = rng.uniform(-30, 30, size=(24, 2))
        gazes = [{"horizontal_deg": float(h), "vertical_deg": float(v)} for h, v in hv]
        batch = allocate_batch(T, model=m, gazes=gazes, strategy=strategy)  # > 16 rows: the engine
        for i in range(T.shape[0]):
            one = allocate(T[i].tolist(), gaze=gazes[i], model=m, strategy=strategy)
            assert one.status == batch.status[i], (name, i)
            np.testing.assert_allclose(one.forces, batch.forces[i], atol=1e-12, err_msg=f"{name} row {i}")
