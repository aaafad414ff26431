"""Force histories (issue 22): the temporal allocation's speed and what its limits change; optional section.

``python -m benchmarks.temporal [--quick] [--no-http] [--figure]``

* **causal, library, one core** (BLAS and numba on one thread): ``allocate_sequence`` over a 1 kHz
  series of pursuit-like segments (a gaze per sample), stateless, with smoothing, and with smoothing,
  rate limits and UPAT activation dynamics, each against the stateless ``allocate_batch`` of the
  same rows in the same run (the ratio per sample). Targets: ≥ 500 000 samples/s, ≤ 1.5× the batch.
  The unattainable steps (where the limits make the torque unattainable) are counted: each one is the
  engine's full lexicographic solve called from Python (:mod:`allocator.temporal._causal`).
* **causal over /v1/stream with state**: one uvicorn worker, one connection, blocks of 1 000 samples
  with ``times_s``, four messages in flight; the stateless stream of the same blocks beside it.
  Target ≥ 100 000 samples/s.
* **whole horizon**: 10 000 steps (Clarabel through qpsolvers), smoothing only and with rate limits.
  Target ≤ 2 s.
* **report**: peak force (N) and peak force rate (N/s, max over muscles and steps of |ΔF|/dt) on the
  paper's six primitive motions (a 10 ms minimum-jerk ramp from rest to each primitive's 1 N·mm torque,
  then a hold; 1 kHz) and on a 1 kHz 15° horizontal saccade (minimum-jerk, 50 ms; torque K θ + B θ̇
  about z with K the UPAT orbital stiffness 2.225 N·mm/rad and B = K · 0.2 s — an illustrative plant,
  the order of the oculomotor plant's long time constant), without limits, with smoothing ρ = 4,
  with a 10 N/s rate limit and with UPAT activation dynamics.

Every timing is the best of a few repetitions on whatever load the machine has; the load average is
recorded with the figures. ``--figure`` writes docs/temporal-saccade.png (force histories of the saccade
with and without smoothing and limits, limited steps marked).
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import numpy as np

__all__ = ["section", "section_markdown", "saccade_series", "primitive_series", "figure"]

DOCS = Path(__file__).resolve().parent.parent / "docs"
TEMPORAL = {"smoothing": 2.0, "rate_limit_N_per_s": 100.0, "activation_ms": "upat"}
SETTINGS = {"stateless": {}, "smoothing": {"smoothing": 2.0}, "smoothing+rate+activation": TEMPORAL}
REPORT = {"none": {}, "smoothing ρ=4": {"smoothing": 4.0}, "rate 10 N/s": {"rate_limit_N_per_s": 10.0},
          "activation upat": {"activation_ms": "upat"},
          "ρ=4 + 10 N/s + upat": {"smoothing": 4.0, "rate_limit_N_per_s": 10.0, "activation_ms": "upat"}}


def _best(fn, reps: int = 3) -> tuple[float, object]:
    fn()
    best, out = np.inf, None
    for _ in range(reps):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def pursuit_series(n: int, seed: int = 0, segment: int = 1000) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(torques (n, 3) N·mm, gazes (n, 2) deg, times (n,) s): 1 kHz segments of smooth pursuit on an
    ellipse (2–6 Hz, ±10°/±5°) with sinusoidal torques of 1.2–4 N·mm per axis."""
    rng = np.random.default_rng(seed)
    T, G = [], []
    t = np.arange(segment) * 1e-3
    for _ in range(-(-n // segment)):
        f = rng.uniform(2.0, 6.0)
        ph = rng.uniform(0, 2 * np.pi, size=3)
        G.append(np.stack([10 * np.sin(2 * np.pi * f * t + ph[0]), 5 * np.cos(2 * np.pi * f * t + ph[1])], axis=1))
        T.append(4.0 * rng.uniform(0.3, 1.0, size=3) * np.sin(2 * np.pi * f * t[:, None] + ph[None, :]))
    return np.vstack(T)[:n], np.vstack(G)[:n], np.arange(n) * 1e-3


def saccade_series(amplitude_deg: float = 15.0, duration_s: float = 0.05, hold_s: float = 0.1, dt: float = 1e-3):
    """(torques (N, 3) N·mm, gazes (N, 2) deg, times (N,) s) of a horizontal adducting saccade of a right
    eye from primary position: minimum-jerk θ(t), torque about +z (adduction) K θ + B θ̇ (module docstring)."""
    K = 2.225  # N·mm/rad, UPAT orbital stiffness (allocator.comparison.suites.ORBITAL_STIFFNESS_NMM_PER_RAD)
    B = 0.2 * K  # N·mm·s/rad
    t = np.arange(int(round((0.01 + duration_s + hold_s) / dt))) * dt
    s = np.clip((t - 0.01) / duration_s, 0.0, 1.0)
    th = np.radians(amplitude_deg) * (10 * s**3 - 15 * s**4 + 6 * s**5)
    thd = np.radians(amplitude_deg) * (30 * s**2 - 60 * s**3 + 30 * s**4) / duration_s * ((t >= 0.01) & (s < 1))
    T = np.zeros((t.size, 3))
    T[:, 2] = K * th + B * thd
    return T, np.stack([np.degrees(th), np.zeros_like(th)], axis=1), t


def primitive_series(model, ramp_s: float = 0.01, hold_s: float = 0.04, dt: float = 1e-3):
    """{primitive name: (torques, None, times)}: a minimum-jerk ramp from rest to the primitive's 1 N·mm
    torque over ``ramp_s``, then a hold (primary gaze)."""
    from allocator.comparison import primitive_requests

    rs = primitive_requests(1.0, model=model)
    t = np.arange(int(round((ramp_s + hold_s) / dt)) + 1) * dt
    s = np.clip(t / ramp_s, 0.0, 1.0)
    mj = 10 * s**3 - 15 * s**4 + 6 * s**5
    return {name: (mj[:, None] * T[None, :], None, t) for name, T in zip(rs.labels, rs.torques)}


def _peaks(seq) -> dict:
    F = np.vstack([seq.initial[None, :], seq.forces])
    dt = np.diff(np.concatenate([[seq.times_s[0] - (seq.times_s[1] - seq.times_s[0])], seq.times_s]))
    rate = np.abs(np.diff(F, axis=0)) / dt[:, None]
    return {"peak_force_N": float(seq.forces.max()), "peak_rate_N_per_s": float(rate.max()),
            "unattainable": int((seq.status != "optimal").sum()), "limited_steps": int(seq.limited_steps.sum()),
            "switches": seq.switches}


def library_section(model, n: int) -> dict:
    import allocator as al
    from allocator.temporal import allocate_sequence
    from threadpoolctl import threadpool_limits

    T, G, t = pursuit_series(n)
    out: dict = {"samples": n}
    with threadpool_limits(1):
        import numba

        numba.set_num_threads(1)
        tb, _ = _best(lambda: al.allocate_batch(T, gazes=G, model=model))
        out["batch_samples_per_s"] = n / tb
        for name, opts in SETTINGS.items():
            ts, s = _best(lambda: allocate_sequence(T, gazes=G, times_s=t, model=model, **opts))
            out[name] = {"samples_per_s": n / ts, "ratio_to_batch": ts / tb, "unattainable": int((s.status != "optimal").sum()),
                         "switches": s.switches, "limited_steps": int(s.limited_steps.sum())}
        # the same with a gaze shared by every sample (the moment matrix once)
        tb1, _ = _best(lambda: al.allocate_batch(T, model=model))
        ts1, s1 = _best(lambda: allocate_sequence(T, times_s=t, model=model, **TEMPORAL))
        out["shared_gaze"] = {"batch_samples_per_s": n / tb1, "samples_per_s": n / ts1, "ratio_to_batch": ts1 / tb1,
                              "unattainable": int((s1.status != "optimal").sum())}
    return out


def stream_section(n: int, block: int = 1000, window: int = 4) -> dict:
    from .httpbench import Server, _stream_rate

    T, G, t = pursuit_series(n, seed=1)
    msgs_t = [json.dumps({"torques": T[k:k + block].tolist(), "gazes_deg": G[k:k + block].tolist(),
                          "times_s": t[k:k + block].tolist()}) for k in range(0, n, block)]
    msgs_b = [json.dumps({"torques": T[k:k + block].tolist(), "gazes_deg": G[k:k + block].tolist()})
              for k in range(0, n, block)]
    out: dict = {"block": block, "window": window}
    with Server(factory="service.app:create_app") as svc:
        url = svc.url.replace("http://", "ws://") + "/v1/stream"
        _stream_rate(url, msgs_b[:5], block, window)
        out["stateless"] = _stream_rate(url, msgs_b, block, window)
        out["temporal"] = _temporal_stream_rate(url, msgs_t, block, window)
    return out


def _temporal_stream_rate(url: str, messages: list[str], block: int, window: int) -> dict:
    """As :func:`benchmarks.httpbench._stream_rate`, after a temporal config on the same connection."""
    import orjson
    from websockets.sync.client import connect

    with connect(url, open_timeout=30, max_size=None, compression=None) as ws:
        ws.send(json.dumps({"type": "config", "temporal": TEMPORAL}))
        assert orjson.loads(ws.recv(timeout=60))["type"] == "config"
        ws.send(messages[0])  # warm-up: the first block (then a reset, so the timed run starts from rest)
        ws.recv(timeout=60)
        ws.send(json.dumps({"type": "reset"}))
        ws.recv(timeout=60)
        t0 = time.perf_counter()
        sent = received = errors = 0
        while received < len(messages):
            while sent < len(messages) and sent - received < window:
                ws.send(messages[sent])
                sent += 1
            errors += orjson.loads(ws.recv(timeout=60)).get("type") == "error"
            received += 1
        elapsed = time.perf_counter() - t0
    return {"messages": len(messages), "samples": len(messages) * block, "elapsed_s": elapsed,
            "samples_per_s": len(messages) * block / elapsed, "errors": errors}


def whole_section(model, n: int) -> dict:
    from allocator.temporal import allocate_sequence

    T, G, t = pursuit_series(n, seed=2)
    allocate_sequence(T[:50], gazes=G[:50], times_s=t[:50], model=model, horizon="whole", smoothing=1.0)
    out: dict = {"steps": n}
    for name, opts in (("smoothing", {"smoothing": 2.0}), ("smoothing+rate", {"smoothing": 2.0, "rate_limit_N_per_s": 1000.0})):
        t0 = time.perf_counter()
        s = allocate_sequence(T, gazes=G, times_s=t, model=model, horizon="whole", **opts)
        out[name] = {"s": time.perf_counter() - t0, "unattainable": int((s.status != "optimal").sum())}
    return out


def report_section(model) -> dict:
    from allocator.temporal import allocate_sequence

    cases = {**{f"primitive {k}": v for k, v in primitive_series(model).items()}, "saccade 15° 1 kHz": saccade_series()}
    return {case: {name: _peaks(allocate_sequence(T, gazes=G, times_s=t, model=model, **opts)) for name, opts in REPORT.items()}
            for case, (T, G, t) in cases.items()}


def figure(model=None, path: Path = DOCS / "temporal-saccade.png") -> Path:
    """Force histories of the 1 kHz saccade: no limits (dashed) and ρ = 4 + 10 N/s + UPAT activation
    (solid), muscles as lines, steps where a rate or activation limit binds marked."""
    import allocator as al
    from allocator.temporal import allocate_sequence, plot_force_histories

    model = model or al.EyeModel.named("miller_demer")
    T, G, t = saccade_series()
    a = allocate_sequence(T, gazes=G, times_s=t, model=model)
    b = allocate_sequence(T, gazes=G, times_s=t, model=model, **REPORT["ρ=4 + 10 N/s + upat"])
    return plot_force_histories(a, b, path, "15° saccade at 1 kHz: per-sample (dashed) vs ρ = 4, 10 N/s, UPAT "
                                            "activation (solid; dots = limited)")


def section(ctx: dict | None = None) -> dict:
    import allocator as al

    ctx = ctx or {}
    quick = bool(ctx.get("quick"))
    log = ctx.get("log", print)
    model = al.EyeModel.named("miller_demer")
    out: dict = {"load_average": list(os.getloadavg()), "cpus": os.cpu_count()}
    log("temporal: causal, library")
    out["library"] = library_section(model, 20_000 if quick else 100_000)
    log("temporal: whole horizon")
    out["whole"] = whole_section(model, 2_000 if quick else 10_000)
    if ctx.get("no_http"):
        out["stream"] = {"skipped": "--no-http"}
    else:
        log("temporal: /v1/stream")
        out["stream"] = stream_section(20_000 if quick else 100_000)
    log("temporal: report")
    out["report"] = report_section(model)
    out["load_average_after"] = list(os.getloadavg())
    return out


def section_markdown(r: dict) -> list[str]:
    lib = r["library"]
    L = [f"Load average {r['load_average'][0]:.1f} → {r['load_average_after'][0]:.1f} on {r['cpus']} CPUs.", "",
         f"Causal, library, one core ({lib['samples']} samples at 1 kHz, a gaze each; stateless batch "
         f"{lib['batch_samples_per_s']:,.0f} samples/s):", "",
         "| settings | samples/s | × batch per sample | unattainable steps | limited steps | switches |",
         "|---|---:|---:|---:|---:|---:|"]
    for name in SETTINGS:
        v = lib[name]
        L.append(f"| {name} | {v['samples_per_s']:,.0f} | {v['ratio_to_batch']:.2f} | {v['unattainable']} | "
                 f"{v['limited_steps']} | {v['switches']} |")
    sg = lib["shared_gaze"]
    L.append(f"| smoothing+rate+activation, one gaze | {sg['samples_per_s']:,.0f} | {sg['ratio_to_batch']:.2f} | "
             f"{sg['unattainable']} | | |")
    st = r["stream"]
    L.append("")
    if "skipped" in st:
        L.append(f"/v1/stream: skipped ({st['skipped']})")
    else:
        L.append(f"/v1/stream, blocks of {st['block']}, {st['window']} in flight: temporal "
                 f"{st['temporal']['samples_per_s']:,.0f} samples/s ({st['temporal']['errors']} errors), stateless "
                 f"{st['stateless']['samples_per_s']:,.0f} samples/s.")
    w = r["whole"]
    L.append("")
    L.append(f"Whole horizon, {w['steps']} steps (Clarabel): " + ", ".join(
        f"{k} {v['s']:.2f} s ({v['unattainable']} unattainable)" for k, v in w.items() if isinstance(v, dict)) + ".")
    L += ["", "| motion | settings | peak force (N) | peak rate (N/s) | limited steps | unattainable |",
          "|---|---|---:|---:|---:|---:|"]
    for case, rows in r["report"].items():
        for name, v in rows.items():
            L.append(f"| {case} | {name} | {v['peak_force_N']:.3f} | {v['peak_rate_N_per_s']:.1f} | "
                     f"{v['limited_steps']} | {v['unattainable']} |")
    return L


if __name__ == "__main__":
    args = sys.argv[1:]
    if "--figure" in args:
        print(figure())
    if args == ["--figure"]:
        sys.exit(0)
    res = section({"quick": "--quick" in args, "no_http": "--no-http" in args})
    (Path(__file__).resolve().parent / "temporal.json").write_text(json.dumps(res, indent=1))
    print("\n".join(section_markdown(res)))
