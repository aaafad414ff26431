"""Compare allocation strategies in batch: a request file as a lab pipeline writes it → every strategy
→ a results directory (Parquet/CSV per request, summary, plots, manifest) and a short verdict.

    python3 examples/batch_compare.py                     # writes runs/batch-compare/
    python3 examples/batch_compare.py OUT_DIR [N]         # N random requests (default 2000)

Steps, each the library call the CLI makes (`eye-alloc compare --input requests.csv --out OUT_DIR`):

1. write ``requests.csv``: N torques (N·mm, head frame; `random_requests(outside_fraction=0.2)`:
   a fifth beyond what the muscles produce at primary position) at gazes spread over ±20° (Fick
   degrees; at its own gaze a torque's attainability differs, so the share left with a residual
   is not exactly a fifth — each request's margin at its own gaze is in ``results.parquet``);
2. read it back with :func:`allocator.comparison.read_requests` (CSV, JSON Lines or Parquet; an
   Excel "CSV UTF-8" BOM and `;`/tab delimiters are read too);
3. :func:`allocator.compare` with every registered strategy (the default, as the CLI and
   ``POST /v1/compare``), then :func:`allocator.comparison.write_comparison`;
4. print, per strategy, from ``summary.csv``: the share of requests left with a residual torque,
   the mean residual norm (N·mm), the share with a negative (pushing) tension, the mean effort
   Σ Fᵢ² (N²) and the median µs per request.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np

import allocator
from allocator.comparison import random_requests, read_requests, write_comparison


def write_request_file(path: Path, n: int, seed: int = 7) -> Path:
    """A CSV with the columns a request file takes: torque_x/y/z (N·mm), gaze_horizontal_deg,
    gaze_vertical_deg (Fick), label."""
    req = random_requests(n, seed=seed, outside_fraction=0.2)
    rng = np.random.default_rng(seed)
    gazes = rng.uniform(-20.0, 20.0, size=(n, 2)).round(1)
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["label", "torque_x", "torque_y", "torque_z", "gaze_horizontal_deg", "gaze_vertical_deg"])
        for i, (t, g) in enumerate(zip(req.torques, gazes)):
            w.writerow([f"trial-{i}", *(f"{x:.6g}" for x in t), *g])
    return path


def main(out: str = "runs/batch-compare", n: str = "2000") -> int:
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    requests = read_requests(write_request_file(out_dir / "requests.csv", int(n)))
    result = allocator.compare(requests)  # every registered strategy, default options
    written = write_comparison(result, out_dir)
    print(f"{len(requests)} requests × {len(result.labels)} strategies → {len(written)} files in {out_dir}/")
    with open(out_dir / "summary.csv", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    print(f"{'strategy':<16} {'residual':>9} {'mean residual':>14} {'negative':>9} {'mean effort':>12} {'µs/request':>11}")
    print(f"{'':<16} {'(share)':>9} {'(N·mm)':>14} {'(share)':>9} {'(N²)':>12} {'(median)':>11}")
    for r in rows:
        print(f"{r['strategy']:<16} {float(r['frac_residual']):>9.1%} {float(r['residual_mean']):>14.4g} "
              f"{float(r['frac_negative']):>9.1%} {float(r['effort_mean']):>12.4g} "
              f"{float(r['us_per_request_p50']):>11.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
