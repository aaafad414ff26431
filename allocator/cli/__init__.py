"""``eye-alloc``: the command-line interface. Each subcommand lives in its own module exposing
``register(subparsers)``; add new ones to ``_SUBCOMMANDS``."""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings
from collections.abc import Sequence

from .. import AllocatorError

__all__ = ["main", "build_parser"]

_SUBCOMMANDS = ("allocate", "compare", "hold", "map", "simulate", "reproduce", "recording", "strategies")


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


def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"eye-alloc: warning: {message}", file=sys.stderr if file is None else file)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with warnings.catch_warnings():
            # A warning is one line on stderr ("eye-alloc: warning: …"), without the source line
            # and file path Python's default format adds.
            warnings.showwarning = _one_line_warning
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
    except OSError as exc:
        # A file the command cannot read or write (compare --out /proc/forbidden): one line, status 2.
        where = f": {exc.filename}" if exc.filename else ""
        print(f"eye-alloc: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
