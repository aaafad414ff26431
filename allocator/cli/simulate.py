"""``eye-alloc simulate``: integrate I θ̈ = T along a trajectory; write the per-step table and a PNG."""

from __future__ import annotations

import argparse
from pathlib import Path

from .. import OptionError
from ..dynamics.plots import plot_simulation
from ..dynamics.simulate import FORMATS, simulate
from ..dynamics.trajectories import INTERPOLATIONS, MOTIONS, load_profile, primitive_motion
from ._common import add_strategy_arguments, add_model_arguments, load_model, parse_options
from ._dynamics_args import add_load_arguments, parse_switch
from ._json import dumps
from ._progress import Progress

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="simulate the globe driven by the allocated muscle forces",
                       description="Constant angular acceleration about a primitive axis (the paper's trajectory), "
                                   "or a gaze/acceleration profile from a file; G is recomputed at every step. "
                                   "Writes one row per time step (Parquet or CSV) and a PNG plot.")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--motion", choices=MOTIONS, help="primitive motion (paper section IV-B)")
    src.add_argument("--profile", metavar="FILE", help="CSV/Parquet with t_s and horizontal_deg, vertical_deg "
                                                       "(gaze) or alpha_x/y/z_rad_s2 (acceleration); or an OpenSim "
                                                       ".mot/.sto of the eye joint's coordinates (model from an .osim "
                                                       "or 'upat')")
    p.add_argument("--interpolation", choices=INTERPOLATIONS, default=None,
                   help="interpolation of a gaze profile or an OpenSim motion: pchip (default; shape-preserving, at "
                        "rest at the first and last key, no overshoot, held segments held) or spline (C² rotation "
                        "spline, overshoots); refused with --motion or an acceleration profile")
    p.add_argument("--angle-deg", type=float, default=10.0, help="rotation reached at the end (deg; default 10)")
    p.add_argument("--acceleration", type=float, default=None, metavar="RAD_S2",
                   help="angular acceleration (rad/s²), instead of --angle-deg")
    p.add_argument("--duration", type=float, default=0.1, help="duration (s; default 0.1, the paper's)")
    p.add_argument("--dt", type=float, default=1e-3, help="time step (s; default 0.001)")
    add_strategy_arguments(p)
    add_load_arguments(p, physiology_default="off", tissue_default="off")
    add_model_arguments(p)
    p.add_argument("--out", required=True, metavar="FILE", help="output table, .parquet or .csv")
    p.add_argument("--format", choices=FORMATS, default=None, help="table format (default: from the suffix)")
    p.add_argument("--plot", default=None, metavar="PNG", help="plot file (default: --out with .png)")
    p.add_argument("--no-plot", action="store_true", help="write no plot")
    p.add_argument("--sto", default=None, metavar="FILE", help="also write an OpenSim .sto of activations "
                                                               "(<muscle>.activation) and forces (N)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    model = load_model(args.model, args.eye)
    if args.motion:
        if args.interpolation is not None:
            raise OptionError("--interpolation", "applies to --profile (a gaze profile or an OpenSim motion); "
                                                 "--motion is a constant acceleration, not interpolated")
        traj = primitive_motion(args.motion, angle_deg=args.angle_deg, acceleration_rad_s2=args.acceleration,
                                duration_s=args.duration, dt_s=args.dt, eye=model.eye)
    elif Path(args.profile).suffix.lower() in (".mot", ".sto"):
        from ..opensim import read_motion

        traj = read_motion(args.profile, model).trajectory(dt_s=args.dt, interpolation=args.interpolation or INTERPOLATIONS[0])
    else:
        traj = load_profile(args.profile, dt_s=args.dt, eye=model.eye, interpolation=args.interpolation)
    progress = Progress(enabled=True)
    try:
        r = simulate(traj, strategy=args.strategy, model=model,
                     physiology=parse_switch(args.physiology, "--physiology"),
                     tissue=parse_switch(args.tissue, "--tissue"), progress=progress, **parse_options(args.option))
        progress.phase(f"writing {Path(args.out).name}")
        out = r.write(args.out, args.format)
        summary = r.summary()
        summary["table"] = str(out)
        if args.sto:
            from ..opensim import simulation_storage

            progress.phase(f"writing {Path(args.sto).name}")
            summary["sto"] = str(simulation_storage(r, model, args.sto, what="both"))
        if not args.no_plot:
            png = Path(args.plot) if args.plot else Path(args.out).with_suffix(".png")
            progress.phase(f"plotting {png.name}")
            summary["plot"] = str(plot_simulation(r, png))
    finally:
        progress.close()
    # A gaze or acceleration profile has no single intended axis: on/off-axis angles are undefined.
    no_axis = "undefined: the trajectory has no single intended axis (a profile, not a primitive motion)"
    print(dumps(summary, reasons={k: no_axis for k in ("final_on_axis_deg", "final_off_axis_deg",
                                                          "final_off_axis_angle_deg")}))
    return 0
