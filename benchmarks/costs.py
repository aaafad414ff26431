"""Calibration of the strategies' cost declarations (``Strategy.cost``): measured against declared.

``python -m benchmarks.costs [--quick]`` runs each case — a strategy with options, a row count and
an inline model of n muscles (the bundled six repeated, every repeat's points moved 0.3 mm and
renamed, so that no two columns of G are equal) — in a **fresh subprocess**, and measures there the
CPU seconds of one ``allocate_batch`` call (``time.process_time``, one BLAS thread) and its peak
memory above the process's resident set before the call (the kernel's high-water mark ``VmHWM``,
reset just before the call through ``/proc/self/clear_refs``). It prints, per case, the declared
:class:`~allocator.formulations.Cost` next to the measurement and their ratio: a declaration is
honest when declared/measured ≥ 1 (it errs high) and useful when the ratio is not far above ~10.

To recalibrate a strategy after changing its algorithm: run this on a quiet machine, read the
measured columns, and update the constants next to the strategy's ``cost`` method (each names the
case it was fitted on). Timings taken on a loaded machine are larger than the quiet ones, so fit
on a quiet run.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from typing import Any

__all__ = ["CASES", "QUICK", "model_of", "measure", "main"]

#: (strategy, options, rows, muscles).
CASES: list[tuple[str, dict[str, Any], int, int]] = [
    ("pseudo_inverse", {}, 10_000, 6),
    ("nonnegative_qp", {}, 10_000, 6),
    ("nonnegative_qp", {}, 2_000, 12),
    ("nonnegative_qp", {"backend": "daqp"}, 500, 6),
    ("min_activation", {}, 2_000, 6),
    ("min_activation", {}, 1, 9),
    ("min_activation", {}, 200, 9),
    ("min_activation", {}, 1, 10),
    ("min_activation", {"method": "milp"}, 20, 6),
    ("recruitment", {}, 10_000, 6),
    ("recruitment", {"p": 10}, 200, 6),
    ("recruitment", {}, 1000, 12),
    ("recruitment", {"criterion": "linear"}, 2000, 6),
    ("recruitment", {"criterion": "min_max"}, 2000, 6),
    ("recruitment", {"criterion": "linear"}, 2, 10),
    ("recruitment", {"criterion": "min_max"}, 2, 9),
    ("recruitment", {"criterion": "linear"}, 2, 12),
    ("recruitment", {"criterion": "min_max"}, 2, 10),
    ("recruitment", {"criterion": "min_max"}, 50, 10),
    ("recruitment", {"criterion": "min_max"}, 3, 11),
    ("recruitment", {"criterion": "linear"}, 3, 14),
]
QUICK = [c for c in CASES if c[2] * max(1, c[3] - 6) <= 2000]


def model_of(n: int) -> dict[str, Any]:
    """An inline model (dict) of ``n`` muscles: the bundled six, repeated with points moved 0.3 mm."""
    import allocator as al

    from allocator.model import resolve_model

    base = resolve_model("miller_demer").to_dict()
    six = base["muscles"]
    if n == len(six):
        return base
    out = []
    for i in range(n):
        m = json.loads(json.dumps(six[i % len(six)]))
        shift = 0.3 * (i // len(six))
        for key in ("origin_mm", "insertion_mm", "pulley_mm"):
            if m.get(key) is not None:
                m[key] = [v + shift * (1 if j == i % 3 else 0) for j, v in enumerate(m[key])]
        m["name"] = f"{m['name']}{i // len(six)}" if i >= len(six) else m["name"]
        out.append(m)
    return {**base, "name": f"inline_{n}", "muscle_set": "custom", "muscles": out}


def _child(strategy: str, options: dict[str, Any], rows: int, muscles: int) -> dict[str, Any]:
    from threadpoolctl import threadpool_limits
    threadpool_limits(1)
    import time

    import numpy as np

    import allocator as al
    from allocator.formulations import make_strategy

    model = al.EyeModel.from_dict(model_of(muscles))
    rng = np.random.default_rng(7)
    # The worst case is priced, so the rows mix the hard kinds: attainable (±3 N·mm), unattainable
    # (±300 N·mm: the fast paths fail, the enumerations visit everything) and tiny (1e-6 N·mm).
    T = rng.normal(size=(rows, 3)) * np.array([3.0, 300.0, 1e-6])[np.arange(rows) % 3][:, None]
    gz = rng.uniform(-30, 30, size=(rows, 2))
    warm = min(rows, 64)  # compiles every kernel the measured call uses (numba), outside the measurement
    al.allocate_batch(T[:warm], strategy=strategy, model=model, gazes=gz[:warm], **options)

    def status(key: str) -> int:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) * 1024
        return 0

    before = status("VmRSS")
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")
    t0 = time.process_time()
    al.allocate_batch(T, strategy=strategy, model=model, gazes=gz, **options)
    cpu = time.process_time() - t0
    peak = status("VmHWM") - before
    declared = make_strategy(strategy, options).cost(rows, muscles)
    return {"cpu_s": cpu, "peak_bytes": max(peak, 0), "declared_cpu_s": declared.cpu_s,
            "declared_peak_bytes": declared.peak_bytes}


def measure(strategy: str, options: dict[str, Any], rows: int, muscles: int, timeout: float = 600) -> dict[str, Any]:
    """One case in a fresh interpreter (so that peak memory is this call's only)."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    arg = json.dumps([strategy, options, rows, muscles])
    out = subprocess.run([sys.executable, "-m", "benchmarks.costs", "--child", arg], capture_output=True,
                         text=True, timeout=timeout, env=env)
    if out.returncode != 0:
        return {"error": out.stderr.strip().splitlines()[-1] if out.stderr.strip() else f"exit {out.returncode}"}
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="only the cases of at most ~2000 row-muscles")
    p.add_argument("--child", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:
        print(json.dumps(_child(*json.loads(args.child))))
        return 0
    print(f"{'strategy':15} {'options':28} {'rows':>6} {'n':>3} {'cpu s':>9} {'decl s':>9} {'ratio':>6} "
          f"{'peak MB':>8} {'decl MB':>8} {'ratio':>6}")
    worst = float("inf")
    for strategy, options, rows, n in (QUICK if args.quick else CASES):
        r = measure(strategy, options, rows, n)
        if "error" in r:
            print(f"{strategy:15} {json.dumps(options):28} {rows:6d} {n:3d}  error: {r['error']}")
            continue
        rc = r["declared_cpu_s"] / max(r["cpu_s"], 1e-6)
        rm = r["declared_peak_bytes"] / max(r["peak_bytes"], 1 << 20)
        worst = min(worst, rc, rm)
        print(f"{strategy:15} {json.dumps(options):28} {rows:6d} {n:3d} {r['cpu_s']:9.4f} {r['declared_cpu_s']:9.4f} "
              f"{rc:6.2f} {r['peak_bytes'] / 2**20:8.1f} {r['declared_peak_bytes'] / 2**20:8.1f} {rm:6.2f}")
    print(f"lowest declared/measured ratio: {worst:.2f} (≥ 1: every declaration errs high)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
