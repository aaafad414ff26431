"""``eye-alloc hold``: the tensions that hold a gaze against passive tissue and passive muscle forces."""

from __future__ import annotations

import argparse

from rich.console import Console
from rich.table import Table

from ..dynamics.hold import hold
from ._common import add_strategy_arguments, add_model_arguments, load_model, parse_options
from ._dynamics_args import add_load_arguments, parse_switch
from ._json import dumps

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("hold", help="tensions that hold a gaze (Listing's law) against passive loads",
                       description="Hold torque kφ − T_passive at a Fick gaze with Listing's-law torsion, and its "
                                   "allocation to the muscles (N, N·mm, head frame).")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--gaze", nargs=2, type=float, metavar=("H", "V"),
                   help="Fick gaze in degrees: horizontal (+ adduction) then vertical (+ elevation)")
    g.add_argument("--motion-file", metavar="FILE", help="OpenSim .mot/.sto of the eye joint's coordinates: hold the "
                                                         "orientation of the row nearest --time")
    p.add_argument("--time", type=float, default=0.0, metavar="S", help="row time for --motion-file (s; default 0): "
                   "the nearest row is held and named; a time outside the motion is an error")
    add_strategy_arguments(p)
    add_load_arguments(p, physiology_default="on", tissue_default="on")
    add_model_arguments(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    model = load_model(args.model, args.eye)
    if args.motion_file:
        from ..opensim import read_motion

        motion = read_motion(args.motion_file, model)
        row = motion.nearest_row(args.time)
        gaze = motion.at(args.time)
        where = f"{args.motion_file} row {row + 1} (t={motion.times_s[row]:g} s, nearest {args.time:g} s)"
    else:
        gaze = {"horizontal_deg": args.gaze[0], "vertical_deg": args.gaze[1]}
        where = f"h={args.gaze[0]:g}°, v={args.gaze[1]:g}°"
    r = hold(gaze, strategy=args.strategy, model=model, physiology=parse_switch(args.physiology, "--physiology"),
             tissue=parse_switch(args.tissue, "--tissue"), **parse_options(args.option))
    if args.json:
        print(dumps(r.to_dict(), indent=2))
        return 0
    console = Console()
    t = Table(title=f"hold gaze {where} · {r.allocation.strategy} · model {r.allocation.model}")
    for col in ("muscle", "tension (N)", "active λF (N)", "passive (N)", "upper F (N)", "Δ length (mm)", "l̃"):
        t.add_column(col, justify="left" if col == "muscle" else "right")
    for i, m in enumerate(r.muscles):
        t.add_row(m, f"{r.tensions[i]:.6f}", f"{r.allocation.tensions[i]:.6f}", f"{r.passive_tensions[i]:.6f}",
                  f"{r.upper[i]:.4f}", f"{r.length_change[i]:+.4f}", f"{r.fiber_length_norm[i]:.4f}")
    console.print(t)
    fmt = lambda v: "[" + ", ".join(f"{x:.6g}" for x in v) + "]"  # noqa: E731
    console.print(f"hold torque (net, N·mm):    {fmt(r.torque)}   (balances tissue {fmt(r.tissue_torque)})")
    console.print(f"passive muscle torque (N·mm): {fmt(r.passive_torque)}")
    console.print(f"active torque requested (N·mm): {fmt(r.active_torque)}")
    console.print(f"residual (N·mm): {fmt(r.residual)}   status: [bold]{r.status}[/bold]")
    return 0
