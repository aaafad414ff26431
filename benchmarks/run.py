"""``python -m benchmarks [--quick] [--no-http] [--out DIR]`` — the side-by-side benchmark.

One run, one set of seeded requests (:mod:`benchmarks.workload`) for every method:

* the project's batched engine (``nonnegative_qp``, backend ``active_set``) at batch sizes 1, 1e3,
  1e5, 1e6: ``allocate_batch`` end to end (validation, G, solve, every diagnostic of the result) and
  the engine alone (the strategy's solve on a prepared problem: forces, statuses, certificates);
* per-call baselines on the first requests of the same sets: daqp through its own API, quadprog,
  clarabel and osqp through qpsolvers, cvxpy + Clarabel with a parametrised problem;
* the floor: the bare matrix product F = P·T with a precomputed 6×3 matrix P = G⁺;
* peak memory of a 1e6-row call (subprocess), G(gaze) throughput, and the HTTP path;
* the workloads labs send (:mod:`benchmarks.calls`, issue 12): a gaze per row, one ``allocate()``
  call per sample, the shared-gaze batch — each interleaved with per-call daqp in the same run;
* optional sections (:data:`OPTIONAL_SECTIONS`): a module of this package that exists and defines
  ``section(ctx) -> dict`` (and optionally ``section_markdown(result) -> list[str]``) is run and
  its result stored under its name; ``ctx`` holds ``model``, ``workloads``, ``quick``, ``no_http``
  and ``log``. A section that fails is reported, not fatal.

Writes ``results.json`` (every number) and ``results.md`` (the tables) to ``--out`` (default: this
directory) and prints the Markdown.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from .baselines import backend_rows, daqp_rows
from .report import markdown
from .timing import best_of
from .workload import UPPER, workloads

HERE = Path(__file__).resolve().parent
SIZES = (1, 1_000, 100_000, 1_000_000)
CASES = ("feasible", "unattainable10", "gazes")
#: Optional sections: (result key, module). Each is skipped when the module does not exist or has no
#: ``section`` function (e.g. ``benchmarks/recruitment.py`` for the recruitment strategies,
#: ``benchmarks/httpbench.py`` for the HTTP rows of issue 12, beside its ``run`` used below).
OPTIONAL_SECTIONS = (("recruitment", "benchmarks.recruitment"), ("opensim", "benchmarks.opensim_bench"),
                     ("qp_tiers", "benchmarks.qp_tiers"),
                     ("http_issue12", "benchmarks.httpbench"), ("coldstart", "benchmarks.coldstart"),
                     ("recording", "benchmarks.recording"), ("gaze_map", "benchmarks.gaze_map"))
#: Per-call baselines: requests timed per case (a prefix of the seeded set).
SUBSAMPLE = {"daqp": 2000, "quadprog": 2000, "clarabel": 500, "osqp": 500, "cvxpy": 300}


def _engine_timings(model, W, sizes, log) -> dict:
    from allocator import allocate_batch
    from allocator.problem import build_problem
    from allocator.formulations import make_strategy

    strat = make_strategy("nonnegative_qp", {})
    resolved = strat.resolve(model)
    P = np.linalg.pinv(model.moment_matrix())  # (6, 3): the floor's precomputed matrix
    out: dict = {}
    for case in CASES:
        wl = W[case]
        out[case] = {}
        for N in sizes:
            T = np.ascontiguousarray(wl.torques[:N])
            gz = None if wl.gazes is None else np.ascontiguousarray(wl.gazes[:N])
            reps = dict(min_reps=3, max_reps=300, budget_s=1.0 if N < 10**6 else 0.1)
            # The model object is passed in, as a stream or the service would do (building the
            # default model from its file on every call would add ≈ 1 ms per call).
            api = best_of(lambda: allocate_batch(T, gazes=gz, model=model), N, **reps)
            problem = build_problem(model, T, gz)
            eng = best_of(lambda: strat.solve(problem, resolved), N, **reps)
            # The floor with BLAS as configured and with one BLAS thread (OpenBLAS threads can be
            # slower on a busy machine for this skinny product): the faster of the two counts.
            floor_reps = dict(reps, min_reps=5)
            floor = best_of(lambda: T @ P.T, N, **floor_reps)
            with threadpool_limits(1, "blas"):
                floor1 = best_of(lambda: T @ P.T, N, **floor_reps)
            floor = floor if floor.best_s <= floor1.best_s else floor1
            raw = strat.solve(problem, resolved)
            statuses = {s: int((raw.status == s).sum()) for s in sorted(set(raw.status))}
            entry = {
                "allocate_batch": api.to_dict(), "engine": eng.to_dict(), "floor": floor.to_dict(),
                "n_reference": int(raw.n_reference), "status_counts": statuses,
                "max_certificate": float(np.nanmax(raw.certificate)),
            }
            if N >= 100_000:
                # The opt-in parallel chunks (ALLOCATOR_THREADS=auto), for comparison.
                os.environ["ALLOCATOR_THREADS"] = "auto"
                try:
                    entry["engine_threads_auto"] = best_of(lambda: strat.solve(problem, resolved), N, **reps).to_dict()
                finally:
                    os.environ.pop("ALLOCATOR_THREADS", None)
            out[case][str(N)] = entry
            log(f"  {case:15s} N={N:>8d}: allocate_batch {api.us_per_request:9.3f} µs/req, "
                f"engine {eng.us_per_request:9.3f}, floor {floor.us_per_request:8.4f}, n_reference {raw.n_reference}")
    return out


def _baselines(model, W, log, scale: float) -> dict:
    from allocator import allocate_batch

    n = model.n_muscles
    w, l, u, a = np.ones(n), np.zeros(n), np.full(n, UPPER), np.ones(3)
    out: dict = {}
    for case in CASES:
        wl = W[case]
        K = max(SUBSAMPLE.values())
        T = wl.torques[:K]
        G = model.moment_matrix() if wl.gazes is None else model.moment_matrix(wl.gazes[:K])
        engine_F = allocate_batch(T, gazes=None if wl.gazes is None else wl.gazes[:K], model=model).forces
        res: dict = {}
        k = max(1, int(SUBSAMPLE["daqp"] * scale))
        Gk = G if G.ndim == 2 else G[:k]
        F_daqp = daqp_rows(Gk, T[:k], w, l, u, a)
        # daqp is the yardstick of the ratios: best of three passes, like the engine's best of repeats.
        td = best_of(lambda: daqp_rows(Gk, T[:k], w, l, u, a), k, min_reps=3, max_reps=3, warmup=0)
        res["daqp"] = {"requests": k, "us_per_request": td.us_per_request, "max_dev_from_daqp": 0.0,
                       "median_us_per_request": td.median_s / k * 1e6}
        res["engine_vs_daqp"] = {"requests": k, "max_dev_from_daqp": float(np.abs(engine_F[:k] - F_daqp).max())}
        for backend in ("quadprog", "clarabel", "osqp", "cvxpy"):
            kb = max(1, int(SUBSAMPLE[backend] * scale))
            Gb = G if G.ndim == 2 else G[:kb]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                backend_rows(backend, Gb, T[:2], w, l, u, a)  # warm-up (cvxpy compiles its problem once)
                t0 = time.perf_counter()
                F = backend_rows(backend, Gb, T[:kb], w, l, u, a)
                dt = time.perf_counter() - t0
            ok = ~np.isnan(F).any(axis=1)
            res[backend] = {"requests": kb, "us_per_request": dt / kb * 1e6, "failed": int((~ok).sum()),
                            "max_dev_from_daqp": float(np.abs(F[ok] - F_daqp[:kb][ok]).max()) if ok.any() else None}
        out[case] = res
        log(f"  {case:15s}: " + ", ".join(f"{b} {r['us_per_request']:.1f} µs" for b, r in res.items() if "us_per_request" in r))
    return out


def _g_throughput(model, gazes, sizes) -> dict:
    out = {}
    for N in sizes:
        gz = np.ascontiguousarray(gazes[:N])
        t = best_of(lambda: model.moment_matrix(gz), N, min_reps=3, budget_s=0.5)
        out[str(N)] = {"gazes_per_s": t.requests_per_s, "us_per_gaze": t.us_per_request}
    return out


def _memory(N: int) -> dict:
    p = subprocess.run([sys.executable, "-m", "benchmarks.memory", str(N)], capture_output=True, text=True,
                       cwd=HERE.parent, timeout=600)
    if p.returncode != 0:
        return {"error": p.stderr[-2000:]}
    return json.loads(p.stdout.strip().splitlines()[-1])


def _optional_sections(ctx: dict, log) -> dict:
    """Run every optional section that exists (see :data:`OPTIONAL_SECTIONS`)."""
    import importlib
    import importlib.util

    out: dict = {}
    for key, module in OPTIONAL_SECTIONS:
        if importlib.util.find_spec(module) is None:
            continue
        try:
            mod = importlib.import_module(module)
        except Exception as exc:  # noqa: BLE001 - report, do not lose the other figures
            out[key] = {"error": f"import failed: {type(exc).__name__}: {exc}"}
            continue
        fn = getattr(mod, "section", None)
        if fn is None:
            continue
        log(f"section {key} ({module}):")
        try:
            out[key] = {"result": fn(ctx), "module": module}
        except Exception as exc:  # noqa: BLE001
            out[key] = {"error": f"{type(exc).__name__}: {exc}", "module": module}
    return out


def _jsonable(o):
    """numpy scalars as numbers; anything else a section returned (a callable, a path) as its text."""
    try:
        return float(o)
    except (TypeError, ValueError):
        return str(o)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="sizes up to 1e5 and small subsamples (a smoke run)")
    ap.add_argument("--no-http", action="store_true", help="skip the HTTP measurements")
    ap.add_argument("--out", type=Path, default=HERE, help="directory for results.json and results.md")
    args = ap.parse_args(argv)

    from allocator import EyeModel, __version__
    from allocator.solvers import worker_count

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    os.environ.pop("ALLOCATOR_THREADS", None)  # the default (one thread) unless measured otherwise
    t_start = time.perf_counter()
    sizes = SIZES[:3] if args.quick else SIZES
    scale = 0.1 if args.quick else 1.0
    model = EyeModel.default()
    log(f"workloads: {max(sizes)} seeded requests per case")
    W = workloads(model, max(max(sizes), 100_000))
    results: dict = {
        "meta": {
            "date_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
            "python": platform.python_version(), "numpy": np.__version__, "allocator": __version__,
            "machine": platform.machine(), "cpus": os.cpu_count(), "engine_threads": worker_count(),
            "load_average": os.getloadavg() if hasattr(os, "getloadavg") else None,
            "model": model.name, "quick": args.quick, "sizes": list(sizes),
        }
    }
    log("engine (allocate_batch and the strategy's solve) and the floor:")
    results["engine"] = _engine_timings(model, W, sizes, log)
    log("per-call baselines:")
    results["baselines"] = _baselines(model, W, log, scale)
    log("G(gaze) throughput:")
    results["g_throughput"] = _g_throughput(model, W["gazes"].gazes, [s for s in sizes if s >= 1000])
    if not args.quick:
        log("peak memory of a 1e6-row allocate_batch (subprocess):")
        results["memory"] = _memory(1_000_000)
    log("the workloads labs send (issue 12), side by side with per-call daqp:")
    from .calls import run as calls_run

    results["calls"] = calls_run(model, W, log, quick=args.quick)
    ctx = {"model": model, "workloads": W, "quick": args.quick, "no_http": args.no_http, "log": log}
    results["sections"] = _optional_sections(ctx, log)
    if not args.no_http:
        log("HTTP (loopback):")
        from .httpbench import run as http_run

        try:
            results["http"] = http_run(W["feasible"].torques, n_single=100 if args.quick else 400,
                                       batch_rows=100_000, batch_reps=1 if args.quick else 3)
        except Exception as exc:  # noqa: BLE001 - report, do not lose the other figures
            results["http"] = {"error": f"{type(exc).__name__}: {exc}"}
    results["meta"]["load_average_end"] = os.getloadavg() if hasattr(os, "getloadavg") else None
    results["meta"]["wall_s"] = time.perf_counter() - t_start
    md = markdown(results)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "results.json").write_text(json.dumps(results, indent=1, default=_jsonable) + "\n")
    (args.out / "results.md").write_text(md)
    print(md)
    return 0


if __name__ == "__main__":  # ``python -m benchmarks.run`` is ``python -m benchmarks``
    raise SystemExit(main())
