"""``eye-alloc``: the command-line interface. Each subcommand lives in its own module exposing
``register(subparsers)``; add new ones to ``_SUBCOMMANDS``."""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from .. import AllocatorError

__all__ = ["main", "build_parser"]

_SUBCOMMANDS = ("allocate", "compare", "hold", "map", "simulate", "reproduce", "strategies")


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


#: Exit status when the reader of stdout went away (``eye-alloc ... | head``): 128 + SIGPIPE, as a
#: shell reports a process killed by SIGPIPE.
EXIT_BROKEN_PIPE = 141


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code = int(args.func(args) or 0)
        sys.stdout.flush()
        return code
    except AllocatorError as exc:
        print(f"eye-alloc: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader closed the pipe: stop quietly. Point stdout at /dev/null so the interpreter's
        # final flush does not raise again ("Exception ignored ... BrokenPipeError").
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_BROKEN_PIPE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
