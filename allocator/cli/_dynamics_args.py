"""Arguments shared by the dynamics subcommands (hold, simulate): physiology and tissue switches."""

from __future__ import annotations

import argparse
import json
from typing import Any

from .. import OptionError

__all__ = ["add_load_arguments", "parse_switch"]


def parse_switch(text: str | None, field: str) -> Any:
    """``on``/``true`` → True, ``off``/``false`` → False, a JSON object → dict, another word → the word
    (a tissue preset); ``None`` → None (use the command's default)."""
    if text is None:
        return None
    low = text.strip().lower()
    if low in ("on", "true", "yes", "1"):
        return True
    if low in ("off", "false", "no", "0"):
        return False
    if low.startswith("{"):
        try:
            value = json.loads(text)
        except json.JSONDecodeError as exc:
            raise OptionError(field, f"is not valid JSON ({exc})") from None
        if not isinstance(value, dict):
            raise OptionError(field, "must be on, off or a JSON object")
        return value
    return text.strip()


def add_load_arguments(p: argparse.ArgumentParser, *, physiology_default: str, tissue_default: str) -> None:
    p.add_argument("--physiology", default=physiology_default, metavar="on|off|JSON",
                   help="Hill-type muscles (Thelen 2003): length-scaled upper bounds and passive tensions; a JSON "
                        "object sets parameters, e.g. '{\"passive\": false}' (default: %(default)s)")
    p.add_argument("--tissue", default=tissue_default, metavar="on|off|upat|collins1981|JSON",
                   help="passive orbital tissue, elastic (N·mm/rad) and viscous (N·mm·s/rad); e.g. "
                        "'{\"elastic_n_mm_per_rad\": 3}' (default: %(default)s)")
