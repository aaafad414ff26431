"""``python -m benchmarks.qp_tiers [--n N]`` — which solver answers each row of the bounded QP.

On the seeded sets of :mod:`benchmarks.qp_sets` (attainable, unattainable, per-row gazes, pinned
bounds, left eye, 12 muscles, parallel and coplanar columns, per-row bounds with a linear term), the
rows each tier answers through ``solve_problem`` (the default backend, the reference for the rest):

* ``kernel_newton``: the compiled kernel's dual Newton solve (attainable rows);
* ``kernel_facets``: the kernel's facet projection (unattainable rows), certified;
* ``reference``: the reference two-phase solve (BVLS + daqp, :mod:`allocator.formulations._qp_reference`);
* ``second_opinion``: Clarabel's two-phase solve where the reference's answer did not certify;
* ``solver_error``: no answer certified;

plus the engine's time per row (under whatever load the machine has: compare within one run).
``section()`` is what ``python -m benchmarks`` imports to add this table to its report.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import numpy as np

from .qp_sets import NAMES, seeded_set

__all__ = ["count_tiers", "section", "section_markdown"]

TIERS = ("kernel_newton", "kernel_facets", "reference", "second_opinion", "solver_error")


def count_tiers(qp) -> dict:
    """{tier: rows} for one problem, and its solve time per row (µs)."""
    from allocator.formulations._qp_solve import solve_problem, statuses

    solve_problem(qp.subset(np.arange(min(50, qp.n_rows))))  # warm caches and compiled code
    t0 = time.perf_counter()
    sol = solve_problem(qp)
    dt = time.perf_counter() - t0
    st = statuses(sol)
    out = Counter({t: 0 for t in TIERS})
    for b, s, a in zip(sol.backend, st, sol.attainable):
        if s == "solver_error":
            out["solver_error"] += 1
        elif b == "dual_newton":
            out["kernel_newton" if a else "kernel_facets"] += 1
        elif b == "reference:clarabel":
            out["second_opinion"] += 1
        else:
            out["reference"] += 1
    return {**{t: int(out[t]) for t in TIERS}, "rows": qp.n_rows, "us_per_row": dt / qp.n_rows * 1e6}


def section(ctx: dict | int = 2000) -> dict:
    N = (500 if ctx["quick"] else 2000) if isinstance(ctx, dict) else int(ctx)
    log = ctx["log"] if isinstance(ctx, dict) else print
    out = {}
    for name in NAMES:
        out[name] = count_tiers(seeded_set(name, N))
        log(f"{name}: " + ", ".join(f"{k} {v}" for k, v in out[name].items() if k in TIERS and v)
            + f" ({out[name]['us_per_row']:.1f} µs/row)")
    return out


def section_markdown(res: dict) -> list[str]:
    lines = ["### Bounded-QP tiers (rows answered by each solver, seeded sets)", "",
             "| set | rows | " + " | ".join(TIERS) + " | µs/row |", "|---|" + "---|" * (len(TIERS) + 2)]
    for name, r in res.items():
        lines.append(f"| {name} | {r['rows']} | " + " | ".join(str(r[t]) for t in TIERS) + f" | {r['us_per_row']:.1f} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.qp_tiers", description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=2000, help="rows per set")
    args = ap.parse_args(argv)
    print("\n".join(section_markdown(section(args.n))))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
