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
    """The model ``--model`` names. A bare bundled name (``upat``, ``volkmann``…) is the bundled model
    even when a file of that name exists in the working directory (a warning says so: write it as a
    path, ``./upat``, to use the file); anything else is a path — ``.osim`` an OpenSim model, other
    files the JSON schema. Every failure is a :class:`ModelError` naming ``--model`` (one line)."""
    import warnings
    from pathlib import Path

    from .. import ModelError
    from ..model import EyeModel, bundled_models, resolve_model

    if name is None:
        return resolve_model(name, eye)
    path = Path(name)
    if name in bundled_models():
        if path.exists():
            warnings.warn(f"--model {name}: the bundled model {name!r} is used, not the file {str(path.resolve())!r} "
                          f"in the working directory (pass ./{name} to use the file)", ModelShadowWarning, stacklevel=2)
        return resolve_model(name, eye)
    if path.is_dir():
        raise ModelError("--model", f"{name!r} is a directory; expected a bundled name ({', '.join(bundled_models())}), "
                                    "a JSON model file or an .osim file")
    if not (name.lower().endswith((".osim", ".json")) or path.exists()):
        return resolve_model(name, eye)  # an unknown bundled name: the library's error lists the choices
    try:
        if name.lower().endswith(".osim"):
            return resolve_model(EyeModel.from_osim(name, eye=eye or "right"), eye)
        return resolve_model(EyeModel.from_file(name), eye)
    except UnicodeDecodeError as exc:
        raise ModelError("--model", f"{name!r} is not UTF-8 text ({exc.reason} at byte {exc.start}); "
                                    "expected a JSON model or an .osim file") from None
    except OSError as exc:
        raise ModelError("--model", f"cannot read {name!r}: {exc.strerror or exc}") from None


class ModelShadowWarning(UserWarning):
    """A bundled model name that is also a file in the working directory (the bundled model is used)."""
