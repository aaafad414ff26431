"""Markdown tables of a benchmark run (the JSON holds every number; this is the readable part)."""

from __future__ import annotations

CASE_TITLES = {
    "feasible": "feasible",
    "unattainable10": "10 % unattainable",
    "gazes": "per-request gazes",
}


def _fmt(x: float | None, digits: int = 3) -> str:
    if x is None:
        return "–"
    if x == 0:
        return "0"
    if abs(x) >= 1e5 or abs(x) < 1e-3:
        return f"{x:.2e}"
    return f"{x:.{digits}g}" if abs(x) < 1 else f"{x:,.{max(0, digits - len(str(int(abs(x)))))}f}"


def _rate(x: float) -> str:
    return f"{x:.3g}" if x < 1e3 else f"{x / 1e3:.3g} k" if x < 1e6 else f"{x / 1e6:.3g} M"


def targets(res: dict) -> list[dict]:
    """Each issue-6 target with its measured value."""
    eng, base = res["engine"], res["baselines"]
    out = []

    def add(name, value, limit, better, unit, note=""):
        ok = None if value is None else (value >= limit if better == "higher" else value <= limit)
        out.append({"target": name, "measured": value, "limit": limit, "better": better, "unit": unit, "met": ok,
                    "note": note})

    for case, need in (("feasible", 20.0), ("unattainable10", 10.0)):
        e = eng[case].get("100000")
        if e is None:
            continue
        d = base[case]["daqp"]["us_per_request"]
        add(f"N=1e5 {CASE_TITLES[case]}: engine vs per-call daqp", d / e["engine"]["us_per_request"], need, "higher", "×")
        add(f"N=1e5 {CASE_TITLES[case]}: allocate_batch vs per-call daqp", d / e["allocate_batch"]["us_per_request"],
            need, "higher", "×", "end to end, incl. the result's diagnostics")
    e = eng["feasible"].get("100000")
    if e is not None:
        c = base["feasible"]["cvxpy"]["us_per_request"]
        add("N=1e5 feasible: engine vs cvxpy + clarabel", c / e["engine"]["us_per_request"], 1000.0, "higher", "×")
        add("N=1e5 feasible: allocate_batch vs cvxpy + clarabel", c / e["allocate_batch"]["us_per_request"], 1000.0,
            "higher", "×")
    e = eng["feasible"].get("1000000")
    if e is not None:
        f = e["floor"]["us_per_request"]
        add("N=1e6 feasible: engine / floor", e["engine"]["us_per_request"] / f, 20.0, "lower", "×")
        add("N=1e6 feasible: allocate_batch / floor", e["allocate_batch"]["us_per_request"] / f, 20.0, "lower", "×")
    mem = res.get("memory", {})
    if "rss_peak_during_call_mib" in mem:
        add("N=1e6 allocate_batch: peak RSS of the process during the call", mem["rss_peak_during_call_mib"], 1024.0,
            "lower", "MiB")
    g = res.get("g_throughput", {})
    if g:
        big = max(g, key=int)
        add(f"G(gaze) for {int(big):,} gazes", g[big]["gazes_per_s"], 5e5, "higher", "gazes/s")
    h = res.get("http", {})
    if "single" in h:
        add("single /v1/allocate latency / echo (median)", h["single"]["ratio_median"], 1.5, "lower", "×")
        add("1e5-row /v1/allocate/batch round trip", h["batch"]["round_trip_s_best"], 1.0, "lower", "s")
    return out


def markdown(res: dict) -> str:
    meta = res["meta"]
    eng, base = res["engine"], res["baselines"]
    L = [
        "# Benchmark results",
        "",
        f"Run {meta['date_utc']} UTC, Python {meta['python']}, numpy {meta['numpy']}, {meta['cpus']} CPUs "
        f"(engine threads {meta['engine_threads']}), load average at start {', '.join(f'{x:.2f}' for x in meta['load_average'] or [])}, "
        f"{meta['wall_s']:.0f} s. Times are the best of several repeats (the median is in `results.json`). "
        "Strategy `nonnegative_qp` with default options (0 ≤ F ≤ 1.471 N, unit weights), default model.",
        "",
        "## Batched engine",
        "",
        "µs per request (requests per second). *allocate_batch*: the public call end to end (validation, G(gaze), "
        "solve, every diagnostic of the result; the `EyeModel` passed in); *engine*: the strategy's solve on a prepared problem (forces, "
        "statuses, certificates); *floor*: F = P·T with a precomputed 6×3 P. *vs daqp*: per-call daqp time / "
        "engine time (higher is faster).",
        "",
        "| case | N | allocate_batch | engine | floor | engine / floor | engine vs daqp | allocate_batch vs daqp | reference rows |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for case in eng:
        d = base[case]["daqp"]["us_per_request"]
        for N, e in eng[case].items():
            a, g, f = e["allocate_batch"], e["engine"], e["floor"]
            L.append(
                f"| {CASE_TITLES[case]} | {int(N):,} | {_fmt(a['us_per_request'])} ({_rate(a['requests_per_s'])}/s) | "
                f"{_fmt(g['us_per_request'])} ({_rate(g['requests_per_s'])}/s) | {_fmt(f['us_per_request'])} | "
                f"{g['us_per_request'] / f['us_per_request']:.1f} | {d / g['us_per_request']:.1f}× | "
                f"{d / a['us_per_request']:.1f}× | {e['n_reference']} |"
            )
    thr = [(c, N, e) for c in eng for N, e in eng[c].items() if "engine_threads_auto" in e]
    if thr:
        L += ["", f"Engine with `ALLOCATOR_THREADS=auto` ({meta['cpus']} threads over the chunks; default is one):", "",
              "| case | N | engine, 1 thread | engine, threads=auto |", "|---|---:|---:|---:|"]
        for c, N, e in thr:
            L.append(f"| {CASE_TITLES[c]} | {int(N):,} | {_fmt(e['engine']['us_per_request'])} | "
                     f"{_fmt(e['engine_threads_auto']['us_per_request'])} |")
    L += [
        "",
        "## Per-call baselines",
        "",
        "µs per request on the first requests of the same sets (count in brackets); an unattainable torque costs "
        "three solves (equality QP, least-residual phase, least effort at that torque). *max dev*: largest "
        "|F − F_daqp| (N) over those requests; the engine row compares the batched result with daqp.",
        "",
        "| method | " + " | ".join(CASE_TITLES[c] for c in base) + " |",
        "|---|" + "---:|" * len(base),
    ]
    methods = ["daqp", "quadprog", "clarabel", "osqp", "cvxpy"]
    for m in methods:
        cells = []
        for c in base:
            r = base[c][m]
            cells.append(f"{_fmt(r['us_per_request'])} ({r['requests']}); max dev {_fmt(r['max_dev_from_daqp'])}"
                         + (f"; {r['failed']} failed" if r.get("failed") else ""))
        L.append(f"| {m} | " + " | ".join(cells) + " |")
    cells = []
    for c in base:
        e = eng[c].get("100000") or eng[c][max(eng[c], key=int)]
        cells.append(f"{_fmt(e['engine']['us_per_request'])} (N={int(max(eng[c], key=int)) if '100000' not in eng[c] else 100000:,}); "
                     f"max dev {_fmt(base[c]['engine_vs_daqp']['max_dev_from_daqp'])}")
    L.append("| **batched engine** | " + " | ".join(cells) + " |")
    g = res.get("g_throughput")
    if g:
        L += ["", "## G(gaze)", "", "| gazes | gazes per second | µs per gaze |", "|---:|---:|---:|"]
        for N, r in g.items():
            L.append(f"| {int(N):,} | {_rate(r['gazes_per_s'])} | {_fmt(r['us_per_gaze'])} |")
    mem = res.get("memory")
    if mem:
        L += ["", "## Memory (1e6 requests, fresh process)", ""]
        if "error" in mem:
            L.append(f"failed: `{mem['error'][-300:]}`")
        else:
            L.append(f"Peak RSS of the whole process during one `allocate_batch` call with {mem['n']:,} feasible "
                     f"torques: {mem['rss_peak_during_call_mib']:.0f} MiB (resident before the call "
                     f"{mem['rss_before_call_mib']:.0f} MiB: interpreter, libraries, the request arrays; the call took "
                     f"{mem['elapsed_s']:.2f} s); peak of the call's own traced allocations "
                     f"{mem['traced_peak_during_call_mib']:.0f} MiB.")
    h = res.get("http")
    if h:
        L += ["", "## HTTP (loopback, one uvicorn worker, kept-alive connection)", ""]
        if "error" in h:
            L.append(f"failed: `{h['error']}`")
        else:
            s = h["single"]
            L += [
                "| request | median ms | p90 ms | count |", "|---|---:|---:|---:|",
                f"| POST /bench/echo (body echoed) | {s['echo']['median_ms']:.3f} | {s['echo']['p90_ms']:.3f} | {s['echo']['count']} |",
                f"| POST /v1/allocate | {s['allocate']['median_ms']:.3f} | {s['allocate']['p90_ms']:.3f} | {s['allocate']['count']} |",
                "",
                f"Ratio allocate / echo (median): {s['ratio_median']:.2f}. One POST /v1/allocate/batch with "
                f"{h['batch']['rows']:,} torques ({h['batch']['request_bytes'] / 2**20:.1f} MiB request, "
                f"{h['batch']['response_bytes'] / 2**20:.1f} MiB response): {h['batch']['round_trip_s_best']:.3f} s round "
                f"trip (server solve {h['batch']['server_solve_time_ms']:.0f} ms; decoding the response in the client "
                f"another {h['batch']['client_json_decode_s_best']:.3f} s).",
            ]
    if res.get("calls"):
        from .calls import markdown as calls_markdown

        L += [""] + calls_markdown(res["calls"])
    for key, sec in (res.get("sections") or {}).items():
        L += ["", f"## Section `{key}`", ""]
        if "error" in sec:
            L.append(f"failed: `{sec['error']}`")
            continue
        import importlib

        fmt = getattr(importlib.import_module(sec["module"]), "section_markdown", None)
        L += fmt(sec["result"]) if fmt else ["```", str(sec["result"])[:4000], "```"]
    L += ["", "## Targets (issue 6)", "", "| target | measured | limit | met |", "|---|---:|---:|---|"]
    for t in targets(res):
        op = "≥" if t["better"] == "higher" else "≤"
        met = "yes" if t["met"] else ("no" if t["met"] is not None else "–")
        L.append(f"| {t['target']} | {_fmt(t['measured'])} {t['unit']} | {op} {_fmt(t['limit'])} {t['unit']} | {met} |")
    return "\n".join(L) + "\n"
