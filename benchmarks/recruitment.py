"""``python -m benchmarks.recruitment [--quick] [--n N]`` — the recruitment strategy, side by side.

One run, one seeded set of N requests with a gaze per row (Fick angles uniform in ±30°, attainable
torques from random activations, as users send a gaze per sample). For each criterion:

* batched: ``allocate_batch(T, gazes=..., strategy="recruitment", criterion=...)`` end to end
  (validation, G per row, solve, certification, every diagnostic), per request;
* baseline: cvxpy + Clarabel through cvxpy's own API, one call per request, with a parametrised
  (DPP) problem compiled once — for ``polynomial`` the criterion problem; for ``min_max`` and
  ``linear`` the LP alone (one solve: the baseline at its cheapest — the tie-break the batched path
  also delivers would be a second solve), on the first ``--calls`` requests.

The figure of merit is the ratio of per-request times measured in this same run. ``section()`` is
what ``benchmarks/run.py`` can import to add these rows to its report.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from allocator import EyeModel, allocate_batch

__all__ = ["section", "markdown", "main", "TARGETS"]

#: Issue 14's targets: batched per-request speed-up over cvxpy + Clarabel per call.
TARGETS = {"polynomial": 100.0, "min_max": 20.0, "linear": 20.0}


def _workload(model: EyeModel, N: int, seed: int = 14):
    rng = np.random.default_rng(seed)
    gz = rng.uniform(-30.0, 30.0, size=(N, 2))
    c = model.lam / model.max_force
    H = model.moment_matrix(gz) / c[None, None, :]
    a = rng.uniform(0.0, 1.0, size=(N, 6)) * (rng.uniform(size=(N, 6)) < 0.75)
    return gz, H, np.einsum("Nij,Nj->Ni", H, a)


def _cvxpy_problem(criterion: str, p: float):
    import cvxpy as cp

    x = cp.Variable(6)
    H, T = cp.Parameter((3, 6)), cp.Parameter(3)
    cons = [H @ x == T, x >= 0, x <= 1]
    obj = {"polynomial": lambda: cp.sum(cp.power(x, p)), "linear": lambda: cp.sum(x),
           "min_max": lambda: cp.max(x)}[criterion]()
    return cp.Problem(cp.Minimize(obj), cons), H, T, x


def _time_cvxpy(criterion, p, H, T, calls):
    import cvxpy as cp

    prob, Hp, Tp, x = _cvxpy_problem(criterion, p)
    Hp.value, Tp.value = H[0], T[0]
    prob.solve(solver=cp.CLARABEL)  # compile once (DPP), outside the timing
    t0 = time.perf_counter()
    sols = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for i in range(calls):
            Hp.value, Tp.value = H[i], T[i]
            prob.solve(solver=cp.CLARABEL)
            sols.append(None if x.value is None else np.array(x.value))
    return (time.perf_counter() - t0) / calls, sols


def section(N: int | dict = 20_000, calls: int = 200, p: float = 3.0, log=print) -> dict:
    """Run every criterion; returns {criterion: {batched_us, cvxpy_us, ratio, target, n_reference,
    statuses, max_diff_vs_cvxpy}} (per-request microseconds). ``N`` may be ``python -m benchmarks``'s
    context dict instead (its ``quick`` picks the sizes)."""
    if isinstance(N, dict):
        ctx = N
        N, calls, log = (2_000, 50, ctx["log"]) if ctx["quick"] else (20_000, 200, ctx["log"])
    model = EyeModel.default()
    gz, H, T = _workload(model, N)
    c = model.lam / model.max_force
    out = {}
    for criterion in ("polynomial", "min_max", "linear"):
        allocate_batch(T[:50], gazes=gz[:50], strategy="recruitment", criterion=criterion, p=p)  # warm imports/caches
        t0 = time.perf_counter()
        r = allocate_batch(T, gazes=gz, strategy="recruitment", criterion=criterion, p=p)
        batched = (time.perf_counter() - t0) / N
        per_call, sols = _time_cvxpy(criterion, p, H, T, calls)
        A = r.forces[:calls] * c
        diffs = [np.abs(A[i] - s).max() for i, s in enumerate(sols) if s is not None]
        out[criterion] = {
            "N": N, "calls": calls, "p": p if criterion == "polynomial" else None,
            "batched_us": batched * 1e6, "cvxpy_us": per_call * 1e6, "ratio": per_call / batched,
            "target": TARGETS[criterion], "n_reference": int(r.n_reference),
            "statuses": {k: int(v) for k, v in zip(*np.unique(r.status.astype(str), return_counts=True))},
            "max_diff_vs_cvxpy": float(max(diffs)) if diffs else float("nan"),
        }
        log(f"{criterion}: batched {batched * 1e6:.1f} µs/request, cvxpy+Clarabel {per_call * 1e6:.0f} µs/call, "
            f"ratio {per_call / batched:.0f}× (target {TARGETS[criterion]:.0f}×), reference rows {r.n_reference}")
    return out


def markdown(res: dict) -> str:
    lines = ["| criterion | N (gaze per row) | batched µs/request | cvxpy + Clarabel µs/call | ratio | target | "
             "reference rows | max |Δa| vs cvxpy |", "|---|---|---|---|---|---|---|---|"]
    for k, v in res.items():
        name = f"{k} (p = {v['p']:g})" if v["p"] else k
        lines.append(f"| {name} | {v['N']} | {v['batched_us']:.1f} | {v['cvxpy_us']:.0f} | {v['ratio']:.0f}× | "
                     f"≥ {v['target']:.0f}× | {v['n_reference']} | {v['max_diff_vs_cvxpy']:.1e} |")
    return "\n".join(lines)


CRITERIA_TABLE = (("polynomial p=2", {"p": 2.0}), ("polynomial p=3", {}), ("min_max", {"criterion": "min_max"}),
                  ("linear", {"criterion": "linear"}))


def primitives_table(magnitude: float = 1.0) -> str:
    """docs/criteria.md's table: the six primitive motions (``primitive_requests``, ``magnitude``
    N·mm, primary gaze) under each criterion — active muscles (a > 10⁻⁶), the largest activation
    and the co-contraction (N·mm, and as the index co / Σ|F|‖g‖)."""
    from allocator.comparison import primitive_requests

    req = primitive_requests(magnitude)
    rows = ["| motion | criterion | active muscles | max activation | co-contraction N·mm (index) | status |",
            "|---|---|---|---|---|---|"]
    model = EyeModel.default()
    for name, opts in CRITERIA_TABLE:
        r = allocate_batch(req.torques, strategy="recruitment", **opts)
        A = r.extra["activation"]
        for i, label in enumerate(req.labels):
            act = [m for m, a in zip(model.muscles, A[i]) if a > 1e-6]
            rows.append(f"| {label} | {name} | {', '.join(act)} | {A[i].max():.4f} | "
                        f"{r.co_contraction[i]:.3f} ({r.co_contraction_index[i]:.2f}) | {r.status[i]} |")
    rows.sort(key=lambda line: (line.split("|")[1] if line.startswith("| ") and "---" not in line and "motion" not in line else ""))
    return "\n".join(rows)


def _inline(k: int) -> EyeModel:
    """k muscles: the six bundled ones repeated, each copy's points moved 0.3 mm (issue 21's attack)."""
    d = EyeModel.default().to_dict()
    out = []
    for j in range(k):
        m = dict(d["muscles"][j % 6])
        m["name"] = f"M{j}"
        shift = 0.3 * (j // 6)
        m["origin_mm"] = [c + shift for c in m["origin_mm"]]
        m["insertion_mm"] = [c + 0.5 * shift for c in m["insertion_mm"]]
        out.append(m)
    d.update(muscles=out, name=f"inline{k}", muscle_set="custom")
    return EyeModel.from_dict(d)


def lp_paths(rows: int = 200, counts=(6, 7, 12, 16), log=print) -> dict:
    """The LP criteria's two exact paths side by side on the same rows (activation units):
    the vertex enumeration (``lp_rows``, six muscles) and HiGHS per row (``highs_rows``), per row;
    then ``allocate_batch`` per row and its peak traced memory for each muscle count (HiGHS beyond
    six). Returns {"six": {criterion: {enumerate_us, highs_us, ratio}}, "counts": [...]}."""
    import tracemalloc

    from allocator.formulations._recruitment_highs import highs_rows
    from allocator.formulations._recruitment_lp import lp_rows

    model = EyeModel.default()
    gz, H, T = _workload(model, rows)
    one, zero = np.ones(6), np.zeros(6)
    six = {}
    for crit in ("min_max", "linear"):
        lp_rows(crit, np.transpose(H[:20], (1, 2, 0)), T[:20].T, one, zero, one)  # warm
        t0 = time.perf_counter()
        lp_rows(crit, np.ascontiguousarray(np.transpose(H, (1, 2, 0))), np.ascontiguousarray(T.T), one, zero, one)
        te = (time.perf_counter() - t0) / rows
        n_h = min(rows, 100)
        t0 = time.perf_counter()
        highs_rows(crit, H[:n_h], T[:n_h], one, zero, one, np.full(n_h, 1e-9 * (1 + np.linalg.norm(T[:n_h], axis=1)).max()))
        th = (time.perf_counter() - t0) / n_h
        six[crit] = {"enumerate_us": te * 1e6, "highs_us": th * 1e6, "ratio": th / te}
        log(f"six muscles {crit}: enumeration {te * 1e6:.0f} µs/row, HiGHS {th * 1e6:.0f} µs/row: "
            f"enumeration {th / te:.1f}× faster")
    counts_out = []
    for k in counts:
        m = _inline(k)
        rng = np.random.default_rng(k)
        g = rng.uniform(-25, 25, size=(20, 2))
        c = m.lam / m.max_force
        Hk = m.moment_matrix(g) / c[None, None, :]
        Tk = np.einsum("Nij,Nj->Ni", Hk, rng.uniform(0, 0.6, size=(20, k)) * (rng.uniform(size=(20, k)) < 0.5))
        for crit in ("min_max", "linear"):
            allocate_batch(Tk[:2], gazes=g[:2], strategy="recruitment", model=m, criterion=crit)
            # Timed without tracemalloc (it slows the Python around the LPs tens of times), traced apart.
            t0 = time.perf_counter()
            r = allocate_batch(Tk, gazes=g, strategy="recruitment", model=m, criterion=crit)
            dt = (time.perf_counter() - t0) / Tk.shape[0]
            tracemalloc.start()
            allocate_batch(Tk, gazes=g, strategy="recruitment", model=m, criterion=crit)
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            row = {"muscles": k, "criterion": crit, "ms_per_row": dt * 1e3, "peak_MB_20_rows": peak / 2**20,
                   "backend": sorted(set(r.backend)), "statuses": sorted(set(r.status))}
            counts_out.append(row)
            log(f"{k} muscles {crit}: {dt * 1e3:.1f} ms/row, peak traced {peak / 2**20:.1f} MB for 20 rows, "
                f"{row['backend']} {row['statuses']}")
    return {"six": six, "counts": counts_out}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.recruitment", description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20_000, help="batched requests (default 2·10⁴)")
    ap.add_argument("--calls", type=int, default=200, help="cvxpy calls timed per criterion")
    ap.add_argument("--quick", action="store_true", help="N = 2000, 50 calls")
    ap.add_argument("--table", action="store_true", help="print docs/criteria.md's primitive-motion table and stop")
    ap.add_argument("--muscles", action="store_true",
                    help="the LP criteria: enumeration vs HiGHS at six muscles, and 7–16-muscle inline models")
    a = ap.parse_args(argv)
    if a.muscles:
        lp_paths(rows=100 if a.quick else 1000)
        return
    if a.table:
        print(primitives_table())
        return
    N, calls = (2000, 50) if a.quick else (a.n, a.calls)
    print(markdown(section(N, calls)))


if __name__ == "__main__":
    main()


def section_markdown(res: dict) -> list[str]:
    """:func:`markdown` as lines, for ``make bench``'s report."""
    return markdown(res).splitlines()
