"""One builder for every result: every field of ``AllocationResult`` and ``BatchResult`` is the same
whichever path answered — the one-request fast path, a small batch answered row by row by the fast
path, the batched engine — for every registered strategy and a plug-in that declares its own fast
path, at every size that takes a different path (1 request; batches of 1, 2, SMALL_BATCH and
SMALL_BATCH + 1 rows). Each comparison walks the dataclass fields, so a new field is compared too
(only ``solve_time_s``, a timing, is skipped). Forces to 1e-12 N and torques to 1e-12 × (1 + ‖T‖)
N·mm (two implementations of the same solve), everything else exactly.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from allocator import AllocationResult, BatchResult, allocate, allocate_batch
from allocator import _api
from allocator._sym3 import cofactors
from allocator.formulations import (STRATEGIES, TOLERANCE_SPEC, FastAnswer, RawSolution, Strategy, register_strategy,
                                    unregister_strategy)
from allocator.formulations.nonnegative_qp import bounds_options, resolve_bounds

SKIP = {"solve_time_s"}
SIZES = (1, 2, _api.SMALL_BATCH, _api.SMALL_BATCH + 1)


class PluginMinNorm(Strategy):
    """A plug-in with its own fast path: unbounded minimum norm F = Gᵀ(GGᵀ)⁻¹T (bounds reported)."""

    name = "plugin_min_norm"
    description = "Test only: minimum norm F = Gᵀ(GGᵀ)⁻¹T with a fast path of its own."
    options_spec = bounds_options() + (TOLERANCE_SPEC,)

    def resolve(self, model):
        return resolve_bounds(self, model)

    def solve(self, problem, resolved):
        G, T = problem.G, problem.torques
        N = T.shape[0]
        F = np.einsum("Nki,Ni->Nk", np.broadcast_to(np.linalg.pinv(G), (N, G.shape[2], 3)), T)
        status = np.where((F < -self.tolerance()).any(axis=1), "negative_tension", "optimal").astype(object)
        return RawSolution(forces=F, status=status, backend=np.full(N, "plugin", dtype=object),
                           certificate=np.full(N, np.nan), extra={"norm": np.linalg.norm(F, axis=1)})

    def fast_path(self, request, scalars):
        cols = request.columns
        S = [sum(c[a] * c[b] for c in cols) for a, b in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))]
        (c00, c01, c02, c11, c12, c22), det = cofactors(S)
        tx, ty, tz = request.torque
        y = ((c00 * tx + c01 * ty + c02 * tz) / det, (c01 * tx + c11 * ty + c12 * tz) / det,
             (c02 * tx + c12 * ty + c22 * tz) / det)
        F = [c[0] * y[0] + c[1] * y[1] + c[2] * y[2] for c in cols]
        status = "negative_tension" if any(f < -scalars["_tol"] for f in F) else "optimal"
        return FastAnswer(F, status, "plugin", extra={"norm": math.sqrt(sum(f * f for f in F))})


@pytest.fixture(scope="module")
def plugin():
    register_strategy(PluginMinNorm)
    yield PluginMinNorm.name
    unregister_strategy(PluginMinNorm.name)


def _requests(model, N, seed):
    """Attainable torques G F (F within 0 … 0.8 N, most muscles on) at gazes within ±25°."""
    rng = np.random.default_rng(seed)
    gz = rng.uniform(-25.0, 25.0, size=(N, 2))
    F = rng.uniform(0.05, 0.8, size=(N, model.n_muscles))
    T = np.einsum("Nik,Nk->Ni", model.moment_matrix(gz), F)
    return T, gz


def _same(a, b, name, tscale, where):
    if name in SKIP:
        return
    x, y = getattr(a, name), getattr(b, name)
    if isinstance(y, np.ndarray) and y.dtype.kind == "f":
        assert isinstance(x, np.ndarray) and x.shape == y.shape, (where, name)
        atol = 1e-12 * tscale
        np.testing.assert_allclose(np.nan_to_num(x, nan=-7.0), np.nan_to_num(y, nan=-7.0), atol=atol, rtol=0,
                                   err_msg=f"{where}: {name}")
        np.testing.assert_array_equal(np.isnan(x), np.isnan(y), err_msg=f"{where}: {name} NaN")
    elif isinstance(y, np.ndarray):
        np.testing.assert_array_equal(x, y, err_msg=f"{where}: {name}")
        assert x.dtype == y.dtype, (where, name, x.dtype, y.dtype)
    elif isinstance(y, float):
        assert (math.isnan(x) and math.isnan(y)) or math.isclose(x, y, abs_tol=1e-12 * tscale, rel_tol=0), \
            (where, name, x, y)
    elif name == "extra":
        assert x.keys() == y.keys(), (where, x.keys(), y.keys())
        for k in y:
            if np.asarray(y[k]).dtype.kind == "f":
                np.testing.assert_allclose(x[k], y[k], atol=1e-12 * tscale, rtol=0, err_msg=f"{where}: extra.{k}")
            else:
                np.testing.assert_array_equal(x[k], y[k], err_msg=f"{where}: extra.{k}")
    elif name == "gazes":
        assert (x is None) == (y is None), where
        if y is not None:
            assert list(x) == list(y), where
    elif name == "minimal_sets" and y is not None:
        assert [sorted(s) for s in x] == [sorted(s) for s in y], where
    elif name == "minimal_sets" and x is not None and isinstance(a, AllocationResult):
        assert sorted(x) == sorted(y), where
    else:
        assert x == y and type(x) is type(y), (where, name, x, y)


def _same_batch(a: BatchResult, b: BatchResult, where: str) -> None:
    tscale = 1.0 + float(np.abs(b.torque).max())
    for f in dataclasses.fields(BatchResult):
        _same(a, b, f.name, tscale, where)


def _same_row(a: AllocationResult, b: AllocationResult, where: str) -> None:
    tscale = 1.0 + float(np.abs(b.torque).max())
    for f in dataclasses.fields(AllocationResult):
        _same(a, b, f.name, tscale, where)


def _strategies():
    return list(STRATEGIES) + ["plugin_min_norm"]


@pytest.mark.parametrize("strategy", _strategies())
@pytest.mark.parametrize("form", ["array", "shared"])
def test_every_path_builds_the_same_result(model, monkeypatch, plugin, strategy, form):
    options = {"all_sets": True} if strategy == "min_activation" else {}
    for N in SIZES:
        T, gz = _requests(model, N, 40 + N)
        gazes = gz if form == "array" else {"horizontal_deg": 8.0, "vertical_deg": -5.0}
        per_row = ([{"horizontal_deg": float(h), "vertical_deg": float(v)} for h, v in gz] if form == "array"
                   else [gazes] * N)
        got = allocate_batch(T, strategy=strategy, gazes=gazes, model=model, **options)
        with monkeypatch.context() as mp:
            mp.setattr(_api, "SMALL_BATCH", 0)  # every batch through the batched engine
            ref = allocate_batch(T, strategy=strategy, gazes=gazes, model=model, **options)
        where = f"{strategy} {form} N={N}"
        assert ref.upper_source and ref.upper_source.startswith("model ")
        _same_batch(got, ref, where)
        for i in range(N):
            one = allocate(T[i].tolist(), strategy=strategy, gaze=per_row[i], model=model, **options)
            _same_row(one, ref.row(i), f"{where} row {i} allocate")
            _same_row(got.row(i), ref.row(i), f"{where} row {i} batch row")
    cls = STRATEGIES[strategy]
    if cls.has_fast_path():
        # The comparison above must have compared the fast path with the engine, not the engine twice.
        strat, resolved, scalars = _api._resolved(strategy, options, model)
        T, gz = _requests(model, 4, 99)
        assert _api._small_batch(strat, resolved, scalars, model, T, gz) is not None
        assert _api.fast_path_accepts(T[0].tolist(), {"horizontal_deg": float(gz[0, 0]),
                                                      "vertical_deg": float(gz[0, 1])}, strategy=strategy, model=model)


def test_upper_source_is_set_at_every_batch_size(model):
    """The regression of issue 20: a 2-row batch (the small-batch path) lost ``upper_source``."""
    T, _ = _requests(model, 17, 3)
    sources = {allocate_batch(T[:k], model=model, upper=1.2).upper_source for k in (1, 2, 16, 17)}
    assert len(sources) == 1 and sources.pop() == "options.upper"
    assert allocate(T[0].tolist(), model=model).upper_source == allocate_batch(T, model=model).upper_source != ""


def test_registered_strategies_that_declare_a_fast_path():
    """The three built-in fast paths are declared by the strategies themselves; recruitment has none."""
    declared = sorted(name for name, cls in STRATEGIES.items() if cls.has_fast_path() and cls is not PluginMinNorm)
    assert declared == ["min_activation", "nonnegative_qp", "pseudo_inverse"]
    assert Strategy.fast_path(STRATEGIES["recruitment"](), None, None) is None
