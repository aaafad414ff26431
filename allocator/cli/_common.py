"""Argument helpers shared by subcommands."""

from __future__ import annotations

import argparse
from typing import Any

from .. import OptionError
from ..problem import parse_option_value

__all__ = ["parse_options", "add_model_arguments", "add_gaze_argument", "add_strategy_arguments"]


def parse_options(pairs: list[str] | None) -> dict[str, Any]:
    """``["k=v", ...]`` → options; values parse as JSON when they can (``upper=1.0``,
    ``weights={"SO":2}``), a comma list becomes a list (``muscles_off=SO,IR``), else a string."""
    out: dict[str, Any] = {}
    for p in pairs or []:
        key, sep, val = p.partition("=")
        if not sep or not key.strip():
            raise OptionError("--option", f"expected key=value, got {p!r}")
        out[key.strip()] = parse_option_value(val)
    return out


def add_model_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--model", default=None, help="bundled geometry name (default: miller_demer), a JSON model file, "
                                                 "or an OpenSim .osim model (its eye muscles, see docs/opensim.md)")
    p.add_argument("--eye", choices=("right", "left"), default=None, help="eye (default: the model's, right)")


def add_strategy_arguments(p: argparse.ArgumentParser, default: str = "nonnegative_qp") -> None:
    """``--strategy`` (its help lists the registry's strategies, so a new one shows up here) and ``--option``."""
    from ..formulations import STRATEGIES

    p.add_argument("--strategy", default=default, help=f"{' | '.join(STRATEGIES)} (default {default})")
    p.add_argument("--option", "-o", action="append", metavar="KEY=VALUE", help="strategy option (repeatable); "
                   "every strategy's options, with type, default and unit: eye-alloc strategies")


def add_gaze_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--gaze", nargs=2, type=float, metavar=("H", "V"), default=None,
        help="Fick gaze in degrees: horizontal (+ adduction) then vertical (+ elevation); Listing's law torsion",
    )


def load_model(name: str | None, eye: str | None):
    from pathlib import Path

    from ..model import EyeModel, resolve_model

    if name is not None and name.lower().endswith(".osim"):
        return resolve_model(EyeModel.from_osim(name, eye=eye or "right"), eye)
    if name is not None and (name.endswith(".json") or Path(name).exists()):
        return resolve_model(EyeModel.from_file(name), eye)
    return resolve_model(name, eye)
