"""``eye-alloc``: the command-line interface. Each subcommand lives in its own module exposing
``register(subparsers)``; add new ones to ``_SUBCOMMANDS``."""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from .. import AllocatorError

__all__ = ["main", "build_parser"]

_SUBCOMMANDS = ("allocate", "compare", "hold", "simulate", "reproduce")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="eye-alloc",
        description="Eye-muscle force allocation (Kim, Imran & Yi 2020). Torques in N·mm, head frame: "
        "+x elevation, +y extorsion, +z adduction (right eye).",
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in _SUBCOMMANDS:
        importlib.import_module(f".{name}", __name__).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except AllocatorError as exc:
        print(f"eye-alloc: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
