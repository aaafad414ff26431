"""``python -m service`` (what ``make serve`` runs): validate the environment, then run uvicorn with
HOST, PORT and WORKERS from it.

A bad variable stops here with one line naming it (as spelled in the environment) and the accepted
range, exit status 2 and no traceback, before uvicorn starts. ``--help`` lists the variables with
their defaults and meanings and exits; the server takes no other arguments.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

import uvicorn
from pydantic import ValidationError

from .settings import Settings
from .settings_errors import describe


def _parser() -> argparse.ArgumentParser:
    lines = []
    for name, f in Settings.model_fields.items():
        value = f.get_default(call_default_factory=True)
        default = "(unset)" if value is None else repr(value)
        lines.append(f"  {name.upper():<24} {f.description or ''} Default: {default}.")
    return argparse.ArgumentParser(
        prog="python -m service",
        description="Run the eye-muscle force allocation HTTP service (uvicorn; what `make serve` runs). "
        "It is configured by environment variables only (or a .env file), checked before it starts.",
        epilog="environment variables:\n" + "\n".join(lines),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )


def main(argv: Sequence[str] | None = None) -> None:
    _parser().parse_args(argv)  # --help prints the settings and exits 0; any other argument is an error (2)
    try:
        s = Settings()
    except ValidationError as exc:
        print(f"service: invalid environment: {describe(exc, Settings)}", file=sys.stderr, flush=True)
        raise SystemExit(2) from None
    uvicorn.run("service.app:create_app", factory=True, host=s.host, port=s.port, workers=s.workers)


if __name__ == "__main__":
    main()
