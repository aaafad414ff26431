"""Cold start (issue 24): what a process pays before its first answer, against a numpy + daqp one-shot.

Every figure is a fresh process, timed from its start by the parent (wall clock), the methods
interleaved round by round in one run and reported as medians and as ratios to the baseline's median
in the same run:

* ``baseline`` — :mod:`benchmarks.oneshot_daqp`: imports numpy and daqp and solves one bounded QP
  (the same 6-muscle problem ``nonnegative_qp`` solves, G given) through daqp's own API;
* ``import`` — ``python -c "import allocator"``;
* ``cli`` — one CLI allocation per process, ``eye-alloc allocate --torque 0 0 10`` (as
  ``python -m allocator.cli``: the console script's very code), kernels loaded from a warm cache;
* ``serve`` — ``python -m service`` (what ``make serve`` runs, one worker) until its first
  ``GET /healthz`` answers 200, warm cache (its start-up includes the kernels' warm-up);
* ``busy_port`` — the same with the port already taken: until it exits (non-zero, one line);
* ``numpy`` and ``numba`` — their own import, for what of the CLI's time no change here can remove.

Targets: cli ≤ 2.5× baseline; import ≤ 0.3 s; serve ≤ 2 s. ``python -m benchmarks.coldstart
[--quick]`` runs this section alone.
"""

from __future__ import annotations

import json
import os
import socket
import statistics
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGETS = {"cli_ratio": 2.5, "import_s": 0.3, "serve_s": 2.0}


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    for k in ("HOST", "PORT", "WORKERS"):
        env.pop(k, None)
    return env


def _timed(argv: list[str], env: dict, timeout: float = 300) -> float:
    t0 = time.perf_counter()
    p = subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)
    dt = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"{argv[1:4]} failed ({p.returncode}): {p.stderr[-500:]}")
    return dt


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _serve_ready(env: dict, timeout: float = 120) -> float:
    port = _free_port()
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "service"], cwd=ROOT, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL, env={**env, "HOST": "127.0.0.1", "PORT": str(port), "WORKERS": "1"})
    try:
        while time.perf_counter() - t0 < timeout:
            if p.poll() is not None:
                raise RuntimeError(f"python -m service exited {p.returncode} before /healthz answered")
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/healthz", timeout=1) as r:
                    if r.status == 200:
                        return time.perf_counter() - t0
            except OSError:
                time.sleep(0.02)
        raise RuntimeError(f"/healthz did not answer within {timeout} s")
    finally:
        p.terminate()
        try:
            p.wait(15)
        except subprocess.TimeoutExpired:
            p.kill()


def _busy_port(env: dict) -> float:
    with socket.socket() as holder:
        holder.bind(("127.0.0.1", 0))
        holder.listen()
        port = holder.getsockname()[1]
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "service"], cwd=ROOT, capture_output=True, text=True, timeout=120,
                           env={**env, "HOST": "127.0.0.1", "PORT": str(port), "WORKERS": "1"})
        dt = time.perf_counter() - t0
    if p.returncode == 0 or "already in use" not in p.stderr:
        raise RuntimeError(f"a busy port was not reported: {p.returncode} {p.stderr[-300:]}")
    return dt


def run(quick: bool = False, log=print) -> dict:
    from allocator import EyeModel

    env = _env()
    model = EyeModel.default()
    G = model.moment_matrix(None)
    problem = json.dumps({"G": G.tolist(), "T": [0.0, 0.0, 10.0], "upper": 1e3})
    py = sys.executable
    methods = {
        "baseline": lambda: _timed([py, "-m", "benchmarks.oneshot_daqp", problem], env),
        "import": lambda: _timed([py, "-c", "import allocator"], env),
        "cli": lambda: _timed([py, "-m", "allocator.cli", "allocate", "--torque", "0", "0", "10"], env),
        "serve": lambda: _serve_ready(env),
        "busy_port": lambda: _busy_port(env),
        "numpy": lambda: _timed([py, "-c", "import numpy"], env),
        "numba": lambda: _timed([py, "-c", "import numba"], env),
    }
    # A warm cache first (untimed): the kernels compiled or loaded once, as after make install.
    _timed([py, "-m", "allocator.solvers"], env, timeout=900)
    rounds = 3 if quick else 7
    times: dict[str, list[float]] = {k: [] for k in methods}
    for r in range(rounds):
        for name, fn in methods.items():
            times[name].append(fn())
        log(f"  coldstart round {r + 1}/{rounds}: " + ", ".join(f"{k} {v[-1]:.2f} s" for k, v in times.items()))
    med = {k: statistics.median(v) for k, v in times.items()}
    base = med["baseline"]
    out = {
        "rounds": rounds,
        "median_s": med,
        "all_s": times,
        "ratio_to_baseline": {k: v / base for k, v in med.items()},
        "targets": {
            "cli_ratio": {"measured": med["cli"] / base, "limit": TARGETS["cli_ratio"]},
            "import_s": {"measured": med["import"], "limit": TARGETS["import_s"]},
            "serve_s": {"measured": med["serve"], "limit": TARGETS["serve_s"]},
        },
    }
    for t in out["targets"].values():
        t["met"] = t["measured"] <= t["limit"]
    return out


def section(ctx: dict) -> dict:
    return run(quick=ctx.get("quick", False), log=ctx.get("log", print))


def section_markdown(res: dict) -> list[str]:
    med, ratio = res["median_s"], res["ratio_to_baseline"]
    names = {
        "baseline": "numpy + daqp one-shot script (baseline)",
        "import": "`import allocator`",
        "cli": "`eye-alloc allocate --torque 0 0 10`",
        "serve": "`make serve` (`python -m service`) to first `/healthz`",
        "busy_port": "`make serve` with the port taken, to its exit",
        "numpy": "`import numpy` alone",
        "numba": "`import numba` alone",
    }
    L = [f"Fresh processes, medians of {res['rounds']} interleaved rounds; warm kernel cache.", "",
         "| process | median s | × baseline |", "|---|---:|---:|"]
    for k, label in names.items():
        L.append(f"| {label} | {med[k]:.3f} | {ratio[k]:.2f} |")
    L += ["", "| target | measured | limit | met |", "|---|---:|---:|---|"]
    units = {"cli_ratio": "×", "import_s": "s", "serve_s": "s"}
    for k, t in res["targets"].items():
        L.append(f"| {k} | {t['measured']:.2f} {units[k]} | ≤ {t['limit']} {units[k]} | {'yes' if t['met'] else 'no'} |")
    return L


def main(argv: list[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m benchmarks.coldstart", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="3 rounds instead of 7")
    args = ap.parse_args(argv)
    res = run(quick=args.quick)
    print("\n".join(section_markdown(res)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
