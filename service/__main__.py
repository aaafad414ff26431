"""``python -m service`` (what ``make serve`` runs): validate the environment, then run uvicorn with
HOST, PORT and WORKERS from it.

A bad variable stops here with one line naming it (as spelled in the environment) and the accepted
range, exit status 2 and no traceback, before uvicorn starts.
"""

from __future__ import annotations

import sys

import uvicorn
from pydantic import ValidationError

from .settings import Settings
from .settings_errors import describe


def main() -> None:
    try:
        s = Settings()
    except ValidationError as exc:
        print(f"service: invalid environment: {describe(exc, Settings)}", file=sys.stderr, flush=True)
        raise SystemExit(2) from None
    uvicorn.run("service.app:create_app", factory=True, host=s.host, port=s.port, workers=s.workers)


if __name__ == "__main__":
    main()
