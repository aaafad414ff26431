"""``compare(requests, strategies)``: one :func:`allocator.allocate_batch` call per strategy (per
partition when the requests are split for Dask), then per-request rows and a per-strategy summary."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from .._api import allocate_batch, resolve_model
from .._errors import OptionError
from .._model import EyeModel
from .attainable import attainable_margins, force_bounds
from .comparison import Comparison
from .requests import as_request_set
from .specs import default_strategies, parse_strategies
from .table import batch_columns, summarise

__all__ = ["compare", "run_partition", "partition_indices"]

Progress = Callable[[int, int, str], None]


def partition_indices(n: int, partitions: int) -> list[np.ndarray]:
    """``partitions`` contiguous, near-equal index blocks covering 0 … n−1 (empty blocks dropped)."""
    return [b for b in np.array_split(np.arange(n), max(1, min(partitions, n))) if b.size]


def run_partition(
    name: str,
    options: dict[str, Any],
    model: EyeModel | dict[str, Any],
    torques: np.ndarray,
    gazes: Any,
    repeats: int = 1,
) -> dict[str, Any]:
    """One strategy on one block of requests: ``allocate_batch`` called ``repeats`` times (the first
    result is kept, every call is timed). Returns :func:`batch_columns` plus ``times_s`` (wall times of
    the calls, s), ``reference_rows``, and the model hash and package version it ran with."""
    m = model if isinstance(model, EyeModel) else EyeModel.from_dict(model)
    # Fresh, owned arrays: buffers deserialised by Dask can be unaligned views, and numpy's SIMD
    # loops then round differently in the last bit; a copy makes every partition start alike.
    torques = np.array(torques, dtype=float, order="C", copy=True)
    if isinstance(gazes, np.ndarray):
        gazes = np.array(gazes, dtype=float, order="C", copy=True)
    times, first = [], None
    # One BLAS thread wherever the call runs: Dask's worker processes start with one
    # (OPENBLAS_NUM_THREADS=1) and a different BLAS thread count can change the last bit of a row.
    with threadpool_limits(limits=1, user_api="blas"):
        for _ in range(repeats):
            t0 = time.perf_counter()
            batch = allocate_batch(torques, strategy=name, model=m, gazes=gazes, **options)
            times.append(time.perf_counter() - t0)
            if first is None:
                first = batch
    out = batch_columns(first)
    out.update(times_s=times, reference_rows=int(first.n_reference), model_hash=m.content_hash, version=_version())
    return out


def _version() -> str:
    from .. import __version__  # imported late: the package imports this module while initialising

    return __version__


def _positive_int(field: str, v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
        raise OptionError(field, f"must be an integer ≥ 1, got {v!r}")
    return int(v)


def compare(
    requests: Any,
    strategies: Sequence[Any] | str | None = None,
    *,
    model: EyeModel | str | None = None,
    eye: str | None = None,
    lower: Any = None,
    upper: Any = None,
    partitions: int | None = None,
    timing_repeats: int = 1,
    dask: Any = None,
    progress: Progress | None = None,
) -> Comparison:
    """Compare allocation strategies on a set of torque requests.

    ``requests``: a :class:`~allocator.comparison.RequestSet`, an (N, 3) torque array (N·mm, head frame) or
    a column mapping (see :func:`~allocator.comparison.requests.as_request_set`). ``strategies``: spec
    strings such as ``"nonnegative_qp"``, ``"nonnegative_qp:backend=osqp"``,
    ``"pseudo_inverse:group=depression"`` (the same strategy may appear with different options), or
    ``(name, options)`` pairs; default (``None``) every registered strategy with default options
    (:func:`~allocator.comparison.default_strategies`). ``lower``/``upper`` (N) are the force bounds of the attainable set
    (default 0 … the model's reference maximum force, those of the bounded strategies; the strategies keep their own options).

    Execution: the requests are split into ``partitions`` contiguous blocks (default 1) and every
    strategy runs one ``allocate_batch`` call per block — by default in-process. ``dask`` =
    ``"local"``, ``"local:W"``, ``"tcp://HOST:PORT"`` or a ``distributed.Client`` runs the same calls as
    tasks on a Dask cluster (strategies × blocks in parallel). The numbers depend on the partition plan
    only, never on where it runs: vectorised solvers may round the last bit differently for a row in a
    different batch, so the plan (not the cluster size) decides the blocks, and a Dask run writes the
    same numbers as an in-process run with the same ``partitions``. ``timing_repeats`` ≥ 1 times each
    call that many times (the first result is kept) for the µs-per-request percentiles.
    ``progress(done, total, what)``: called with ``done = 0`` when the calls start (after the attainable
    set) and after each call (``done`` of ``total`` = strategies × blocks calls, ``what`` the finished
    call's strategy label).
    """
    t_start = time.perf_counter()
    m = resolve_model(model, eye)
    req = as_request_set(requests)
    specs = parse_strategies(default_strategies() if strategies is None else strategies, m)
    repeats = _positive_int("timing_repeats", timing_repeats)
    partitions = _positive_int("partitions", 1 if partitions is None else partitions)
    l, u = force_bounds(m, lower, upper)
    N = len(req)

    t0 = time.perf_counter()
    margin, attainable = attainable_margins(req.torques, model=m, gazes=req.gaze_argument(), lower=l, upper=u)
    t_att = time.perf_counter() - t0

    def run_with(execute: Callable[[list[tuple[Any, ...]], list[str]], list[dict[str, Any]]], n_parts: int,
                 model_arg: Any) -> tuple[list[np.ndarray], list[dict[str, Any]]]:
        blocks = partition_indices(N, n_parts)
        tasks, names = [], []
        for s in specs:
            for b in blocks:
                T, g = req.select(b)
                tasks.append((s.name, s.options, model_arg, T, g, repeats))
                names.append(s.label)
        return blocks, execute(tasks, names)

    if dask is None:
        def local(tasks, names):
            out = []
            if progress is not None:
                progress(0, len(tasks), "")
            for k, args in enumerate(tasks):
                out.append(run_partition(*args))
                if progress is not None:
                    progress(k + 1, len(tasks), names[k])
            return out

        blocks, results = run_with(local, partitions, m)
        execution = {"engine": "in-process", "partitions": len(blocks)}
    else:
        from .dask_runner import dask_client, run_tasks

        with dask_client(dask) as (client, info):
            blocks, results = run_with(lambda t, n: run_tasks(client, run_partition, t, progress, n), partitions,
                                       m.to_dict())
        execution = dict(info, partitions=len(blocks))
        for r in results:
            if r["model_hash"] != m.content_hash or r["version"] != _version():
                raise OptionError("dask", f"a worker ran package {r['version']} with model hash {r['model_hash'][:12]}; "
                                          f"expected {_version()} and {m.content_hash[:12]} (install the same package on the workers)")
    execution["timing_repeats"] = repeats

    rows, timings = _assemble(req, specs, m, blocks, results, margin, attainable)
    summary = summarise(rows, [s.label for s in specs], timings)
    timings_all = {"attainable_s": t_att, "total_s": time.perf_counter() - t_start, "strategies": timings}
    return Comparison(req, specs, m, rows, summary, margin, attainable, l, u, timings_all, execution)


def _assemble(req, specs, model, blocks, results, margin, attainable):
    """Stack partition results into strategy-major per-request columns (see ``table.row_schema``)."""
    N, S = len(req), len(specs)
    nb = len(blocks)
    cols: dict[str, list[np.ndarray]] = {}
    timings: dict[str, dict[str, Any]] = {}
    solve_us = []
    for k, s in enumerate(specs):
        parts = results[k * nb:(k + 1) * nb]
        for key in ("status", "tensions", "residual", "residual_norm", "active_count", "negative_count", "effort",
                    "max_tension", "internal_load", "co_contraction", "backend"):
            cols.setdefault(key, []).append(np.concatenate([p[key] for p in parts]))
        us = [1e6 * np.asarray(p["times_s"]) / b.size for p, b in zip(parts, blocks)]
        solve_us.append(np.concatenate([np.full(b.size, np.median(x)) for x, b in zip(us, blocks)]))
        timings[s.label] = {
            "calls_s": [list(map(float, p["times_s"])) for p in parts],
            "total_time_s": float(sum(p["times_s"][0] for p in parts)),
            "us_per_request_samples": np.concatenate(us).tolist(),
            "reference_rows": int(sum(p["reference_rows"] for p in parts)),
        }
    cat = {k: np.concatenate(v) for k, v in cols.items()}
    g = req.gaze_array
    rows: dict[str, np.ndarray] = {
        "request": np.tile(np.arange(N, dtype=np.int64), S),
        "label": np.tile(np.asarray(req.label_list, dtype=str), S),
        "torque_x": np.tile(req.torques[:, 0], S),
        "torque_y": np.tile(req.torques[:, 1], S),
        "torque_z": np.tile(req.torques[:, 2], S),
        "gaze_horizontal_deg": np.tile(g[:, 0], S),
        "gaze_vertical_deg": np.tile(g[:, 1], S),
        "attainable": np.tile(attainable, S),
        "attainable_margin": np.tile(margin, S),
        "strategy": np.repeat(np.asarray([s.label for s in specs], dtype=str), N),
        "strategy_name": np.repeat(np.asarray([s.name for s in specs], dtype=str), N),
        "strategy_options": np.repeat(np.asarray([s.options_json for s in specs], dtype=str), N),
        "status": cat["status"],
    }
    for j, mu in enumerate(model.muscles):
        rows[f"tension_{mu}"] = cat["tensions"][:, j]
    for a, axis in enumerate("xyz"):
        rows[f"residual_{axis}"] = cat["residual"][:, a]
    for key in ("residual_norm", "active_count", "negative_count", "effort", "max_tension", "internal_load",
                "co_contraction", "backend"):
        rows[key] = cat[key]
    rows["solve_time_us"] = np.concatenate(solve_us)
    return rows, timings
