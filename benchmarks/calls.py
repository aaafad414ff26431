"""The workloads labs send (issue 12), each against per-call daqp in the same run, side by side.

Rows (every one a ratio: per-call daqp time per request / the method's time per request, so higher
is faster, measured interleaved — the two sides alternate in rounds and each keeps its best round,
so a burst of load on this shared machine hits both):

* ``per_row_gaze_batch``: ``allocate_batch`` of N = 1e5 requests, every one at its own Fick gaze
  (an (N, 2) array), end to end (G, solve, every diagnostic) — vs daqp per call with G given;
* ``single_<strategy>``: one ``allocate()`` call per sample, a new gaze each call (a gaze mapping,
  a torque list, as a tool calling the library per sample does) for ``nonnegative_qp``,
  ``pseudo_inverse`` and ``min_activation`` — vs daqp per call on the same samples with G given
  (daqp does not compute G; the library call does); timed in chunks of 20 samples, alternating,
  each side's best per chunk summed (:func:`_interleaved_chunks`);
* ``small_batch_<strategy>``: ``allocate_batch`` of 8 requests at their own gazes (the small-batch
  path: each strategy's fast path per row, one result builder) — vs daqp per call (no target: it
  shows that path's cost per request beside the single calls);
* ``shared_gaze_batch``: ``allocate_batch`` of N = 1e5 torques at one gaze (primary position), end
  to end — vs daqp per call.

daqp solves the same bounded QP (``benchmarks.baselines.daqp_rows``: its own API, one call per
request, the lexicographic sequence for unattainable torques — none in these sets). The rows also
report how many single calls the small-problem fast path answered itself.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from .baselines import daqp_rows
from .workload import UPPER

#: Issue 12 targets: minimum speed-up over per-call daqp (single calls: maximum slow-down, 1/×).
TARGETS = {
    "per_row_gaze_batch": ("≥", 10.0),
    "single_nonnegative_qp": ("≤", 4.0),
    "single_pseudo_inverse": ("≤", 4.0),
    "single_min_activation": ("≤", 20.0),
    "shared_gaze_batch": ("≥", 20.0),
}


def _interleaved(a: Callable[[], object], na: int, b: Callable[[], object], nb: int, rounds: int,
                 budget_s: float) -> tuple[float, float, int]:
    """Best time per request of ``a`` (na requests per call) and ``b``, alternating; at least
    ``rounds`` rounds, more while under ``budget_s``. Returns (a s/request, b s/request, rounds)."""
    a()
    b()
    best_a = best_b = float("inf")
    k, t_start = 0, time.perf_counter()
    while k < rounds or (time.perf_counter() - t_start < budget_s and k < 10 * rounds):
        t0 = time.perf_counter()
        a()
        t1 = time.perf_counter()
        b()
        t2 = time.perf_counter()
        best_a, best_b = min(best_a, (t1 - t0) / na), min(best_b, (t2 - t1) / nb)
        k += 1
    return best_a, best_b, k


def _interleaved_chunks(a: Callable[[int, int], object], b: Callable[[int, int], object], S: int, chunk: int,
                        rounds: int) -> tuple[float, float]:
    """Per-call workloads in short chunks: ``a(s, e)`` and ``b(s, e)`` handle samples s:e. Every
    chunk is timed ``rounds`` times for each side, alternating, and each side's time is the sum of
    its best time per chunk — so both sides are timed in blocks of similar, short duration (a long
    block is more likely to be preempted on a loaded machine). Returns (a, b) s per sample."""
    a(0, min(chunk, S))
    b(0, min(chunk, S))
    edges = list(range(0, S, chunk)) + [S]
    best_a = [float("inf")] * (len(edges) - 1)
    best_b = list(best_a)
    for _ in range(rounds):
        for j, (s, e) in enumerate(zip(edges[:-1], edges[1:])):
            t0 = time.perf_counter()
            a(s, e)
            t1 = time.perf_counter()
            b(s, e)
            t2 = time.perf_counter()
            best_a[j], best_b[j] = min(best_a[j], t1 - t0), min(best_b[j], t2 - t1)
    return sum(best_a) / S, sum(best_b) / S


def run(model, W, log, quick: bool = False) -> dict:
    from allocator import allocate, allocate_batch
    from allocator.solvers import fast_path_accepts

    n = model.n_muscles
    w, l, u, a = np.ones(n), np.zeros(n), np.full(n, UPPER), np.ones(3)
    N = 100_000
    K = 300 if quick else 1000  # daqp requests per round
    rounds = 3 if quick else 5
    out: dict = {}

    def row(name: str, method_s: float, daqp_s: float, k: int, **extra) -> None:
        ratio = daqp_s / method_s
        if name in TARGETS:
            op, limit = TARGETS[name]
            measured = ratio if op == "≥" else 1.0 / ratio
            target = f"≥ {limit:g}× faster" if op == "≥" else f"≤ {limit:g}× daqp's time"
            met = measured >= limit if op == "≥" else measured <= limit
        else:
            target, met = "(none)", None
        out[name] = {"us_per_request": method_s * 1e6, "daqp_us_per_request": daqp_s * 1e6, "speedup_vs_daqp": ratio,
                     "target": target, "met": met, "rounds": k, **extra}
        log(f"  {name:24s} {method_s * 1e6:9.3f} µs/request, daqp {daqp_s * 1e6:7.2f} µs: "
            f"{'speed-up' if ratio >= 1 else 'slow-down'} {ratio if ratio >= 1 else 1 / ratio:.2f}× "
            f"(target {target})")

    # Per-row gazes, N = 1e5, end to end.
    gw = W["gazes"]
    T, gz = np.ascontiguousarray(gw.torques[:N]), np.ascontiguousarray(gw.gazes[:N])
    Gk = model.moment_matrix(gz[:K])
    Gk = np.ascontiguousarray(Gk)
    d, m, k = _interleaved(lambda: daqp_rows(Gk, T[:K], w, l, u, a), K,
                           lambda: allocate_batch(T, gazes=gz, model=model), N, rounds, 4.0)
    dev = float(np.abs(allocate_batch(T[:K], gazes=gz[:K], model=model).forces - daqp_rows(Gk, T[:K], w, l, u, a)).max())
    row("per_row_gaze_batch", m, d, k, N=N, max_dev_from_daqp_N=dev)

    # One allocate() call per sample, a new gaze each call.
    S = 200 if quick else 500
    gazes = [{"horizontal_deg": float(h), "vertical_deg": float(v)} for h, v in gz[:S]]
    torques = [t.tolist() for t in T[:S]]
    Gs = np.ascontiguousarray(model.moment_matrix(gz[:S]))
    for strategy in ("nonnegative_qp", "pseudo_inverse", "min_activation"):
        def calls(s, e, strategy=strategy):
            for i in range(s, e):
                allocate(torques[i], gaze=gazes[i], model=model, strategy=strategy)

        k = 3 * rounds
        d, m = _interleaved_chunks(lambda s, e: daqp_rows(Gs[s:e], T[s:e], w, l, u, a), calls, S, 20, k)
        fast = sum(fast_path_accepts(list(t), g, strategy=strategy, model=model) for t, g in zip(torques, gazes))
        row(f"single_{strategy}", m, d, k, samples=S, fast_path_share=fast / S)

    # Small batches (8 rows, a gaze each): the fast path per row, one result builder.
    B = 8
    for strategy in ("nonnegative_qp", "pseudo_inverse", "min_activation"):
        def batches(s, e, strategy=strategy):
            for j in range(s, e, B):
                allocate_batch(T[j:min(j + B, e)], gazes=gz[j:min(j + B, e)], model=model, strategy=strategy)

        k = 3 * rounds
        d, m = _interleaved_chunks(lambda s, e: daqp_rows(Gs[s:e], T[s:e], w, l, u, a), batches, S, 4 * B, k)
        row(f"small_batch_{strategy}", m, d, k, samples=S, rows_per_batch=B)

    # Shared gaze (primary position), N = 1e5, end to end.
    fw = W["feasible"]
    Tf = np.ascontiguousarray(fw.torques[:N])
    G0 = model.moment_matrix()
    d, m, k = _interleaved(lambda: daqp_rows(G0, Tf[:K], w, l, u, a), K, lambda: allocate_batch(Tf, model=model), N,
                           rounds, 4.0)
    row("shared_gaze_batch", m, d, k, N=N)
    return out


def markdown(res: dict) -> list[str]:
    titles = {
        "per_row_gaze_batch": "`allocate_batch`, N = 1e5, a gaze per row (end to end)",
        "single_nonnegative_qp": "`allocate()` one call, new gaze each call: `nonnegative_qp`",
        "single_pseudo_inverse": "`allocate()` one call, new gaze each call: `pseudo_inverse`",
        "single_min_activation": "`allocate()` one call, new gaze each call: `min_activation`",
        "small_batch_nonnegative_qp": "`allocate_batch` of 8 rows, a gaze each: `nonnegative_qp`",
        "small_batch_pseudo_inverse": "`allocate_batch` of 8 rows, a gaze each: `pseudo_inverse`",
        "small_batch_min_activation": "`allocate_batch` of 8 rows, a gaze each: `min_activation`",
        "shared_gaze_batch": "`allocate_batch`, N = 1e5, one shared gaze (end to end)",
    }
    L = [
        "## The workloads labs send (issue 12): side by side with per-call daqp",
        "",
        "Each row alternates the method and per-call daqp (own API, G given) in rounds on the same seeded "
        "requests and keeps each side's best round; the ratio is daqp's time per request over the method's.",
        "",
        "| path | µs per request | daqp µs per call | ratio | target | met |",
        "|---|---:|---:|---:|---|---|",
    ]
    for key, title in titles.items():
        r = res.get(key)
        if r is None:
            continue
        ratio = r["speedup_vs_daqp"]
        cell = f"{ratio:.1f}× faster" if ratio >= 1 else f"{1 / ratio:.2f}× slower"
        note = f" (fast path answered {r['fast_path_share']:.0%})" if "fast_path_share" in r else ""
        L.append(f"| {title}{note} | {r['us_per_request']:.3f} | {r['daqp_us_per_request']:.2f} | {cell} | "
                 f"{r['target']} | {'—' if r['met'] is None else ('yes' if r['met'] else 'no')} |")
    return L
