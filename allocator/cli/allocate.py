"""``eye-alloc allocate``: one torque → six tensions, residual and status."""

from __future__ import annotations

import argparse

from rich.console import Console
from rich.table import Table

from .. import allocate
from ..problem import parse_strategy_spec
from ..formulations import STRATEGIES
from ._common import add_gaze_argument, add_model_arguments, load_model, parse_options
from ._json import dumps

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("allocate", help="allocate one torque to the muscles",
                       description="Allocate one torque (N·mm, head frame) and print tensions, residual and status.")
    p.add_argument("--torque", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"),
                   help="torque in N·mm: x (+ elevation), y (+ extorsion), z (+ adduction) for a right eye")
    p.add_argument("--strategy", default="nonnegative_qp",
                   help=f"{' | '.join(STRATEGIES)}, optionally with options: name:key=value,key=value")
    p.add_argument("--option", "-o", action="append", metavar="KEY=VALUE", help="strategy option (repeatable); "
                   "every strategy's options, with type, default and unit: eye-alloc strategies")
    add_gaze_argument(p)
    add_model_arguments(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    model = load_model(args.model, args.eye)
    gaze = None if args.gaze is None else {"horizontal_deg": args.gaze[0], "vertical_deg": args.gaze[1]}
    name, spec_options = parse_strategy_spec(args.strategy)
    r = allocate(args.torque, strategy=name, model=model, gaze=gaze, **{**spec_options, **parse_options(args.option)})
    if args.json:
        print(dumps(r.to_dict(), indent=2))
        return 0
    console = Console()
    t = Table(title=f"{r.strategy} · model {r.model} ({r.eye} eye) · backend {r.backend}")
    for col in ("muscle", "force F (N)", "tension λF (N)", "bound"):
        t.add_column(col, justify="right" if col != "muscle" else "left")
    for m, f, ten in zip(r.muscles, r.forces, r.tensions):
        t.add_row(m, f"{f:.6f}", f"{ten:.6f}", r.bound[m])
    console.print(t)
    fmt = lambda v: "[" + ", ".join(f"{x:.6g}" for x in v) + "]"  # noqa: E731
    console.print(f"requested torque (N·mm): {fmt(r.torque)}")
    console.print(f"produced torque  (N·mm): {fmt(r.produced_torque)}")
    console.print(f"residual torque  (N·mm): {fmt(r.residual)}  (norm {r.residual_norm:.3g})")
    console.print(f"status: [bold]{r.status}[/bold]   active: {', '.join(r.active) or '-'}"
                  + (f"   negative: {', '.join(r.negative)}" if r.negative else ""))
    console.print(f"internal load (N): {r.internal_load:.6g}   co-contraction (N·mm): {r.co_contraction:.6g}")
    return 0
