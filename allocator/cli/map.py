"""``eye-alloc map``: a field of gaze — each muscle's tension (and the total force, active count, attainability
margin, status) over a horizontal × vertical grid of gazes, for the hold torque or a given torque."""

from __future__ import annotations

import argparse
import sys

from ..comparison.gaze_field import DEFAULT_GRID_DEG, QUANTITIES, gaze_field
from ..comparison.gaze_field_output import write_gaze_field
from ._common import add_model_arguments, add_strategy_arguments, load_model, parse_options
from ._json import dumps

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    lo, hi, n = DEFAULT_GRID_DEG
    p = sub.add_parser("map", help="field of gaze: tensions (and more) over a horizontal × vertical gaze grid",
                       description="Allocate at every gaze of a horizontal × vertical Fick grid (Listing's-law torsion) "
                                   "the hold torque kφ against the orbital tissue's elastic torque (default) or a given "
                                   "torque, and write heat maps (one per muscle in anatomical layout, N), the numbers "
                                   "(gaze_field.parquet / .csv) and manifest.json.")
    p.add_argument("--torque", nargs=3, type=float, default=None, metavar=("X", "Y", "Z"),
                   help="the same torque at every gaze, N·mm (head frame); default: the hold torque at each gaze")
    p.add_argument("--horizontal", nargs=3, type=float, default=None, metavar=("MIN", "MAX", "N"),
                   help=f"horizontal gaze grid, degrees (+ adduction) and count (default {lo:g} {hi:g} {n})")
    p.add_argument("--vertical", nargs=3, type=float, default=None, metavar=("MIN", "MAX", "N"),
                   help=f"vertical gaze grid, degrees (+ elevation) and count (default {lo:g} {hi:g} {n})")
    p.add_argument("--quantity", action="append", choices=QUANTITIES, default=None,
                   help="what to draw (repeatable; default all: " + ", ".join(QUANTITIES) + ")")
    p.add_argument("--tissue", default="on", help="tissue for the hold torque: on (UPAT) or a preset name")
    add_strategy_arguments(p)
    add_model_arguments(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created if needed)")
    p.add_argument("--no-plot", action="store_true", help="write the numbers only")
    p.set_defaults(func=run)


def _grid(value: list[float] | None, flag: str):
    import numpy as np

    from .. import GazeError

    if value is None:
        return None
    lo, hi, n = value
    if n != int(n) or not 1 <= n <= 1001:
        raise GazeError(flag, f"the count must be a whole number from 1 to 1001, got {n:g}")
    return np.linspace(lo, hi, int(n))


def run(args: argparse.Namespace) -> int:
    model = load_model(args.model, args.eye)
    tissue = True if args.tissue == "on" else args.tissue
    field = gaze_field(args.torque, strategy=args.strategy, model=model,
                       horizontal_deg=_grid(args.horizontal, "--horizontal"),
                       vertical_deg=_grid(args.vertical, "--vertical"), tissue=tissue, **parse_options(args.option))
    print(f"eye-alloc map: {field!r}; writing {args.out}", file=sys.stderr)
    paths = write_gaze_field(field, args.out, quantities=tuple(args.quantity or QUANTITIES), plots=not args.no_plot)
    print(dumps({"out": args.out, "files": [p.name for p in paths], "gazes": int(field.status.size),
                 "statuses": field.status_counts()}, indent=2))
    return 0
