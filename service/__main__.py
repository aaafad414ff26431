"""``python -m service`` (what ``make serve`` runs): validate the environment, then run uvicorn with
HOST, PORT and WORKERS from it.

A bad variable stops here with one line naming it (as spelled in the environment) and the accepted
range, exit status 2 and no traceback, before uvicorn starts. So does a port another process holds
(exit status 1): uvicorn would only find out after the app's start-up (the kernels' warm-up) has run.
``--help`` lists the variables with their defaults and meanings and exits; the server takes no other
arguments.
"""

from __future__ import annotations

import argparse
import errno
import socket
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


def port_problem(host: str, port: int) -> str | None:
    """Why ``host:port`` cannot be listened on (in use, not permitted, no such address), or None. The
    socket is bound as uvicorn binds it (``SO_REUSEADDR``, so a closed server's TIME_WAIT is no
    obstacle) and closed again at once."""
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except socket.gaierror as exc:
        return f"HOST={host!r} is not an address of this machine ({exc.strerror})"
    family, kind, proto, _, address = infos[0]
    with socket.socket(family, kind, proto) as sock:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind(address)
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                return f"port {port} on {host} is already in use (another server?); set PORT to a free one"
            return f"cannot listen on {host}:{port}: {exc.strerror}"
    return None


def main(argv: Sequence[str] | None = None) -> None:
    _parser().parse_args(argv)  # --help prints the settings and exits 0; any other argument is an error (2)
    try:
        s = Settings()
    except ValidationError as exc:
        print(f"service: invalid environment: {describe(exc, Settings)}", file=sys.stderr, flush=True)
        raise SystemExit(2) from None
    problem = port_problem(s.host, s.port)
    if problem is not None:
        print(f"service: {problem}", file=sys.stderr, flush=True)
        raise SystemExit(1)
    uvicorn.run("service.app:create_app", factory=True, host=s.host, port=s.port, workers=s.workers)


if __name__ == "__main__":
    main()
