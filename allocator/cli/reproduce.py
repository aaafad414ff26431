"""``eye-alloc reproduce``: replay the paper; write report.md, PNG figures and reproduction.json."""

from __future__ import annotations

import argparse

from ..reproduction import Setting, reproduce
from ._common import add_model_arguments, load_model
from ._json import dumps

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("reproduce", help="replay the paper's claims into a report",
                       description="Tables 1, 3 and 4, every 2- and 3-muscle group, min_activation, and the "
                                   "paper's trajectories; writes DIR/report.md, DIR/*.png, DIR/reproduction.json "
                                   "(claims with verdicts) and DIR/details.json.")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created)")
    p.add_argument("--angle-deg", type=float, default=10.0,
                   help="rotation reached after 0.1 s, which fixes the unstated acceleration (deg; default 10)")
    p.add_argument("--dt", type=float, default=1e-3, help="time step (s; default 0.001)")
    p.add_argument("--quick", action="store_true", help="short setting: 10 steps, coarse hold sweep")
    add_model_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    model = load_model(args.model, args.eye)
    base = Setting.quick() if args.quick else Setting()
    setting = Setting(angle_deg=args.angle_deg, duration_s=base.duration_s,
                      dt_s=base.dt_s if args.quick else args.dt, hold_step_deg=base.hold_step_deg,
                      hold_range_deg=base.hold_range_deg, short=base.short)
    cmd = "eye-alloc reproduce --out DIR" + (" --quick" if args.quick else "")
    if args.angle_deg != 10.0:
        cmd += f" --angle-deg {args.angle_deg:g}"
    if not args.quick and args.dt != 1e-3:
        cmd += f" --dt {args.dt:g}"
    result = reproduce(args.out, model=model, setting=setting, command=cmd)
    print(dumps({"out": args.out, "files": result["files"], "verdicts": result["summary"],
                      "claims": [{"id": c["id"], "verdict": c["verdict"]} for c in result["claims"]]}, indent=2))
    return 0
