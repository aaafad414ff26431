"""``eye-alloc strategies``: every strategy, its options and the solver backends installed here.

Read from the library's registry (:func:`allocator.strategies`, :func:`allocator.backends`), so a
strategy or option added to the library shows up without touching the CLI.
"""

from __future__ import annotations

import argparse
from typing import Any

from rich.console import Console
from rich.table import Table

from .. import backends, strategies
from ._json import dumps

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("strategies", help="list strategies, their options (type, default, unit) and backends",
                       description="List every allocation strategy with its options (type, default, unit, "
                                   "meaning) and the solver backends installed on this machine. Options are "
                                   "passed as --option KEY=VALUE to allocate, hold and simulate.")
    p.add_argument("name", nargs="?", default=None, help="show only this strategy")
    p.add_argument("--json", action="store_true", help="print the registry as JSON")
    p.set_defaults(func=run)


def _text(v: Any) -> str:
    if v is None:
        return "-"
    return v if isinstance(v, str) else dumps(v, indent=None)


def run(args: argparse.Namespace) -> int:
    found = strategies()
    if args.name is not None:
        from .. import UnknownStrategyError

        names = [s["name"] for s in found]
        if args.name not in names:
            raise UnknownStrategyError("strategy", f"unknown strategy {args.name!r}", choices=names)
        found = [s for s in found if s["name"] == args.name]
    installed = list(backends())
    if args.json:
        print(dumps({"strategies": found, "backends": installed}))
        return 0
    console = Console()
    for s in found:
        console.print(f"[bold]{s['name']}[/bold]: {s.get('description', '')}")
        t = Table(show_edge=False, pad_edge=False)
        for col in ("option", "type", "default", "unit", "meaning"):
            t.add_column(col, overflow="fold")
        for o in s.get("options", []):
            meaning = o.get("doc") or o.get("description") or ""
            if o.get("choices"):
                meaning += f" Choices: {', '.join(map(str, o['choices']))}."
            t.add_row(o["name"], str(o.get("type", "")), _text(o.get("default")), o.get("unit") or "-", meaning)
        console.print(t)
        console.print()
    console.print(f"[bold]backends installed[/bold] (nonnegative_qp --option backend=NAME): {', '.join(installed)}")
    return 0
