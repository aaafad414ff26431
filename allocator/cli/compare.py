"""``eye-alloc compare``: strategies × requests → per-request results, summary, plots, manifest."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from rich import box
from rich.console import Console
from rich.table import Table

from .. import OptionError
from ..comparison import (
    INPUT_FORMATS,
    SUITES,
    compare,
    default_strategies,
    parse_strategies,
    read_requests,
    suite_requests,
    write_comparison,
)
from ..comparison.runner import partition_indices
from ..comparison.table import SUMMARY_HEADERS, SUMMARY_NOTE, summary_cells
from ._common import load_model
from ._progress import Progress

__all__ = ["register"]

_EPILOG = """\
input file columns: torque_x, torque_y, torque_z (N·mm, head frame: +x elevation, +y extorsion,
+z adduction for a right eye); optional gaze_horizontal_deg, gaze_vertical_deg (Fick degrees, both or
neither), label and time_s (s: the samples' times, for --temporal). Formats by extension: .csv, .jsonl/.ndjson, .parquet/.pq.

output in --out DIR: results.parquet, results.csv, summary.csv, summary.md, tensions.png (≤ 12
requests), residuals.png, active_count.png, attainable_set.png, manifest.json.

examples:
  eye-alloc compare --suite primitives --out runs/prim
  eye-alloc compare --suite random --n 2000 --seed 1 --strategies nonnegative_qp \\
      nonnegative_qp:backend=osqp min_activation --out runs/rand --dask local:2
  eye-alloc compare --input requests.csv --strategies pseudo_inverse:group=depression --out runs/file
  eye-alloc compare --input track.csv --temporal smoothing=4,rate_limit_N_per_s=10,activation_ms=upat --out runs/seq
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "compare", help="compare strategies over many torque requests",
        description="Run several allocation strategies over a request file or a built-in suite and write "
                    "per-request results, a summary table, plots and a manifest.",
        epilog=_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--input", metavar="FILE", help="request file (CSV, JSON Lines or Parquet)")
    src.add_argument("--suite", choices=SUITES, help="built-in request suite")
    src.add_argument("--motion-file", metavar="FILE", help="OpenSim .mot/.sto of the eye joint's coordinates (model "
                                                           "from an .osim or 'upat'): holding torques K·φ along it "
                                                           "(--stiffness); Listing's-law orientations only")
    p.add_argument("--input-format", choices=INPUT_FORMATS, default=None, help="override the format from the extension")
    p.add_argument("--strategies", nargs="+", metavar="SPEC", default=None,
                   help="strategy specs 'name' or 'name:key=value,...' (default: every strategy, "
                        f"{' '.join(default_strategies())}, as POST /v1/compare)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created; files in it are replaced)")
    g = p.add_argument_group("suites")
    g.add_argument("--magnitude", type=float, default=1.0, help="primitives: torque magnitude, N·mm (default 1)")
    g.add_argument("--n", type=int, default=1000, help="random: number of torques (default 1000)")
    g.add_argument("--seed", type=int, default=0, help="random: seed (default 0)")
    g.add_argument("--outside-fraction", type=float, default=0.1,
                   help="random: fraction strictly outside the attainable set (default 0.1)")
    g.add_argument("--gaze", nargs=2, type=float, metavar=("H", "V"), default=None,
                   help="primitives/random: Fick gaze in degrees, + adduction / + elevation (default primary)")
    g.add_argument("--grid-limit", type=float, default=30.0, help="gaze-grid: ± limit in degrees (default 30)")
    g.add_argument("--grid-step", type=float, default=5.0, help="gaze-grid: step in degrees (default 5)")
    g.add_argument("--stiffness", type=float, default=2.225,
                   help="gaze-grid: orbital stiffness K, N·mm/rad, holding torque K·θ (default 2.225, UPAT model)")
    b = p.add_argument_group("attainable set")
    b.add_argument("--upper", type=float, default=None, help="upper force bound of the set, N (default: the model's reference maximum force, 1.471 for the bundled models)")
    x = p.add_argument_group("execution")
    x.add_argument("--dask", metavar="CLUSTER", default=None,
                   help="run on Dask: local, local:WORKERS or tcp://HOST:PORT (default: in-process)")
    x.add_argument("--partitions", type=int, default=1,
                   help="split the requests into this many blocks: one allocate_batch call per strategy and block, "
                        "in-process or as Dask tasks (default 1). The numbers depend on this plan only, not on "
                        "where it runs")
    x.add_argument("--timing-repeats", type=int, default=3,
                   help="time each allocate_batch call this many times for the µs percentiles (default 3)")
    x.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    x.add_argument("--sto", action="store_true", help="also write <strategy>.sto per strategy in --out (OpenSim "
                                                      "storage: <muscle>.activation and tensions in N)")
    x.add_argument("--plot-gaze", nargs=2, type=float, metavar=("H", "V"), default=None,
                   help="Fick gaze (degrees) at which attainable_set.png draws the set; requests at other gazes "
                        "appear only in its margin panel (default: primary position)")
    x.add_argument("--temporal", metavar="SPEC", default=None,
                   help="also allocate the requests as a time series (nonnegative_qp along the samples): "
                        "'smoothing=4,rate_limit_N_per_s=10,activation_ms=upat' (also rate_limit_N_per_s.<muscle>=, "
                        "dt_s= when the requests carry no time_s column or .mot times, horizon=causal|whole); "
                        "writes sequence.csv and force-histories.png (docs/temporal.md)")
    x.add_argument("--quiet", "-q", action="store_true", help="no progress bar and no table (for pipelines)")
    from ._common import add_model_arguments

    add_model_arguments(p)
    p.set_defaults(func=run)


class _AllocationRows:
    """The library's call-count progress of :func:`compare` as rows allocated of strategies × requests.

    In-process the calls run in order (strategy-major, blocks in order), so the rows are exact; on a
    Dask cluster calls finish in any order and the rows are the calls' share of the total (blocks differ
    by at most one row)."""

    def __init__(self, bar: Progress, labels: list[str], n_rows: int, partitions: int, dask: bool):
        self.bar, self.labels, self.n, self.dask = bar, labels, n_rows, dask
        sizes = [b.size for b in partition_indices(n_rows, partitions)] * len(labels)
        self.cum = [sum(sizes[:k]) for k in range(len(sizes) + 1)]

    def __call__(self, done: int, total: int, what: str) -> None:
        rows_total = self.n * len(self.labels)
        if self.dask:
            rows = round(rows_total * done / total) if total else 0
            self.bar(rows, rows_total, "allocating on the Dask cluster · rows")
            return
        running = self.labels[min(done, total - 1) * len(self.labels) // total] if total else ""
        self.bar(self.cum[done] if done < len(self.cum) else rows_total, rows_total,
                 f"allocating · rows · {running}" if done < total else "allocating · rows · done")


def _summary_table(result: Any, console: Console) -> Table:
    """The rows of ``summary.md`` as a rich table. Numbers are never cut: when the terminal is too
    narrow for one row per strategy, the table is transposed (one column per strategy, numbered)."""
    rows = summary_cells(result.summary)
    widths = [max([len(r[k]) for r in rows] + [len(w) for w in h.split()]) for k, h in enumerate(SUMMARY_HEADERS)]
    # Fixed widths (rich's own shrinking can crop no-wrap columns): the spec column gets what is left
    # after the numbers (cell padding 1 + 1, one separator between columns, box edges 1 + 1),
    # folding long specs, down to 16 characters.
    widths[0] = min(widths[0], console.width - 2 - sum(w + 3 for w in widths[1:]) - 2)
    if widths[0] >= min(16, max(len(r[0]) for r in rows)):
        t = Table(title=result.title(), box=box.SIMPLE_HEAD, padding=(0, 1))
        t.add_column(SUMMARY_HEADERS[0], overflow="fold", width=widths[0])
        for k, h in enumerate(SUMMARY_HEADERS[1:], start=1):
            t.add_column(h.replace(" ", "\n"), justify="right", no_wrap=True, width=widths[k])
        for cells in rows:
            t.add_row(*cells)
        return t
    t = Table(title=result.title(), box=box.SIMPLE_HEAD, padding=(0, 1),
              caption="\n".join(f"#{i + 1} = {r[0]}" for i, r in enumerate(rows)), caption_justify="left")
    t.add_column("metric", no_wrap=True)
    for i in range(len(rows)):
        t.add_column(f"#{i + 1}", justify="right", no_wrap=True)
    for k, h in enumerate(SUMMARY_HEADERS[1:], start=1):
        t.add_row(h, *[r[k] for r in rows])
    return t


def _requests(args: argparse.Namespace, model: Any):
    if args.input is not None:
        return read_requests(args.input, args.input_format)
    if args.motion_file is not None:
        from ..opensim import motion_requests, read_motion

        return motion_requests(read_motion(args.motion_file, model), model, stiffness=args.stiffness)
    gaze = None if args.gaze is None else tuple(args.gaze)
    if args.suite == "primitives":
        return suite_requests("primitives", model=model, magnitude=args.magnitude, gaze=gaze)
    if args.suite == "random":
        return suite_requests("random", model=model, n=args.n, seed=args.seed, outside_fraction=args.outside_fraction,
                              gaze=gaze, upper=args.upper)
    if gaze is not None:
        raise OptionError("--gaze", "does not apply to the gaze-grid suite (it sets the gazes)")
    return suite_requests("gaze-grid", model=model, limit_deg=args.grid_limit, step_deg=args.grid_step,
                          stiffness=args.stiffness)


def run(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    model = load_model(args.model, args.eye)
    # Everything is validated and computed before the output directory is touched.
    requests = _requests(args, model)
    specs = parse_strategies(default_strategies() if args.strategies is None else args.strategies, model)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise OptionError("--out", f"{out} exists and is not a directory")
    temporal = None
    if args.temporal is not None:
        from ._temporal import parse_temporal, run_temporal

        times = requests.times_s
        if args.motion_file:
            from ..opensim import read_motion

            times = read_motion(args.motion_file, model).times_s
        temporal = run_temporal(requests, model, parse_temporal(args.temporal), times)
    progress = Progress(enabled=not args.quiet)
    try:
        progress.phase(f"attainable set · {len(requests):,} requests")
        rows = _AllocationRows(progress, [s.label for s in specs], len(requests),
                               1 if args.partitions is None else args.partitions, args.dask is not None)
        result = compare(requests, specs, model=model, upper=args.upper, partitions=args.partitions,
                         timing_repeats=args.timing_repeats, dask=args.dask, progress=rows)
        arguments = {k: v for k, v in vars(args).items() if k != "func"}
        plot_gaze = None if args.plot_gaze is None else {"horizontal_deg": args.plot_gaze[0],
                                                         "vertical_deg": args.plot_gaze[1]}
        written = write_comparison(result, out, plots=not args.no_plots, plot_gaze=plot_gaze, progress=progress,
                                   manifest_extra={"cli_arguments": arguments,
                                                   "cli_wall_time_s": time.perf_counter() - t0})
        if args.sto:
            from ..opensim import comparison_storages, read_motion

            progress.phase("writing .sto files")
            times = read_motion(args.motion_file, model).times_s if args.motion_file else None
            written = [*written, *comparison_storages(result, out, times_s=times)]
    finally:
        progress.close()
    if temporal is not None:
        from ._temporal import write_temporal

        written = [*written, *write_temporal(*temporal, out, plots=not args.no_plots)]
    if not args.quiet:
        console = Console()
        console.print(_summary_table(result, console))
        console.print(SUMMARY_NOTE, style="dim")
        console.print(f"wrote {len(written)} files to {out}/ ({', '.join(p.name for p in written)})")
    return 0
