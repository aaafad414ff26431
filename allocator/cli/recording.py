"""``eye-alloc recording``: an eye-tracker recording → per-sample torques and muscle tensions, files and plots."""

from __future__ import annotations

import argparse
import json

from rich.console import Console
from rich.table import Table

from ..recording import FILTERS, FORMATS, process_recording
from ._common import add_model_arguments, load_model, parse_options
from ._dynamics_args import add_load_arguments, parse_switch

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("recording", help="muscle force histories from an eye-tracker recording (.asc/.edf/csv/...)",
                       description="Read a tracker recording, split it into valid segments (blinks and gaps never "
                                   "interpolated), differentiate with a zero-phase filter, compute the torques "
                                   "(inertia, tissue, passive muscle; N·mm, head frame, head assumed fixed) and "
                                   "allocate them to the muscles. Writes samples.parquet/.csv, tensions.sto, "
                                   "manifest.json, validation.md and plots into --out.")
    p.add_argument("file", metavar="FILE", help="the recording")
    p.add_argument("--format", choices=FORMATS, default=None, help="file format (default: from the suffix)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--strategy", default="nonnegative_qp", help="any strategy (eye-alloc strategies)")
    p.add_argument("--option", "-o", action="append", metavar="KEY=VALUE", help="strategy option (repeatable)")
    add_load_arguments(p, physiology_default="on", tissue_default="on")
    add_model_arguments(p)
    g = p.add_argument_group("input (tables and pixels)")
    g.add_argument("--units", choices=("deg", "px"), default=None, help="table gaze units (default deg)")
    g.add_argument("--time-column", default=None, help="table time column")
    g.add_argument("--x-column", default=None, help="table rightward gaze column")
    g.add_argument("--y-column", default=None, help="table upward (deg) or downward (px) gaze column")
    g.add_argument("--time-unit", choices=("s", "ms"), default=None, help="table time unit (default s)")
    g.add_argument("--screen", default=None, metavar="JSON",
                   help='screen geometry for pixels: {"width_px":1920,"height_px":1080,"width_cm":53,'
                        '"height_cm":30,"distance_cm":60}')
    f = p.add_argument_group("processing")
    f.add_argument("--filter", choices=FILTERS, default="savgol", help="differentiation filter (default savgol)")
    f.add_argument("--window-ms", type=float, default=10.0, help="Savitzky–Golay window, ms (default 10)")
    f.add_argument("--order", type=int, default=2, help="SG polynomial / Butterworth order (default 2)")
    f.add_argument("--cutoff-hz", type=float, default=75.0, help="Butterworth cut-off, Hz (default 75)")
    f.add_argument("--margin-ms", type=float, default=50.0, help="trim at segment edges, ms (default 50)")
    f.add_argument("--temporal", default=None, metavar="on|off|JSON",
                   help="allocate each valid segment as one sequence (allocator.allocate_sequence; no state across "
                        "gaps): on = its defaults, or a JSON object with smoothing (ρ ≥ 0), rate_limit_N_per_s (N/s), "
                        "activation_ms (ms or \"upat\") and horizon (causal|whole), e.g. "
                        "'{\"smoothing\": 1, \"activation_ms\": \"upat\"}' (default off: each sample on its own)")
    f.add_argument("--no-plots", action="store_true", help="skip the figures")
    f.add_argument("--no-validation", action="store_true", help="skip the comparison with measured tensions")
    f.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=run)


def _on(value):
    """The switches default to on here (as for ``hold``): ``None`` (not given) → True."""
    return True if value is None else value


def _temporal(text):
    """``--temporal``: None/off → None (static), on → True, a JSON object → its options."""
    v = parse_switch(text, "--temporal")
    if isinstance(v, str):
        from .. import OptionError

        raise OptionError("--temporal", f"must be on, off or a JSON object, got {v!r}",
                          choices=("on", "off", "JSON object"))
    return None if v is False else v


def run(args: argparse.Namespace) -> int:
    model = load_model(args.model, args.eye) if args.model else None
    table = {k: v for k, v in (("units", args.units), ("time_column", args.time_column), ("x_column", args.x_column),
                               ("y_column", args.y_column), ("time_unit", args.time_unit)) if v is not None}
    screen = None
    if args.screen:
        try:
            screen = json.loads(args.screen)
        except json.JSONDecodeError as exc:
            from .. import OptionError

            raise OptionError("--screen", f"must be a JSON object ({exc})") from None
    r = process_recording(
        args.file, format=args.format, eye=args.eye, screen=screen, strategy=args.strategy, model=model,
        physiology=_on(parse_switch(args.physiology, "--physiology")), tissue=_on(parse_switch(args.tissue, "--tissue")),
        filter={"method": args.filter, "window_ms": args.window_ms, "order": args.order, "cutoff_hz": args.cutoff_hz},
        margin_ms=args.margin_ms, validate=not args.no_validation, progress=not args.quiet, table_options=table,
        temporal=_temporal(args.temporal),
        **parse_options(args.option))
    paths = r.write(args.out, plots=not args.no_plots)
    if args.quiet:
        return 0
    c = Console()
    man = r.manifest
    c.print(f"{man['input']['source']['name']}: {man['input']['eye']} eye, {man['input']['n_samples']} samples, "
            f"{man['segments']} segments, {man['samples']['in_segments']} in segments; {man['saccades_detected']} saccades")
    c.print(f"status: {man['status_counts']}")
    al = man["allocation"]
    if "temporal" in al:
        c.print(f"temporal ({al['temporal']['horizon']}): {al['switches']} active-set switches; samples bound by a "
                f"rate limit {al['limited_samples']['rate']}, by activation dynamics {al['limited_samples']['activation']}")
    if r.validation:
        t = Table(title="validation against measured tensions (no tuning)")
        for col in ("claim", "measured", "ours", "verdict"):
            t.add_column(col)
        for cl in r.validation["claims"]:
            t.add_row(cl["claim"], cl["measured"], cl["ours"], cl["verdict"])
        c.print(t)
    c.print(f"wrote {len(paths)} files to {args.out}")
    return 0
