"""Write (or check) the OpenAPI document the app serves: ``python -m service.openapi [--check] [PATH]``.

``make openapi`` writes the response examples (``python -m service.examples`` →
``service/openapi_examples/*.json``) and then ``openapi/openapi.json``, which embeds them; the tests fail when
that file differs from what the app serves at /openapi.json.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from collections.abc import Callable
from typing import Any

# The post-processing of the served document lives in service.openapi_document (the app imports it;
# this writer imports the app: no circle). Re-exported for importers of the former names.
from .openapi_document import OPTIONAL_BEARER, SERVERS, finish, install, restore_examples  # noqa: F401

DEFAULT_PATH = Path(__file__).resolve().parent.parent / "openapi" / "openapi.json"


def spec() -> dict[str, Any]:
    """The spec of an app with default settings (the spec does not depend on settings)."""
    from .app import create_app
    from .settings import Settings

    return create_app(Settings(api_token=None)).openapi()


def render(doc: dict[str, Any]) -> str:
    return json.dumps(doc, indent=2, ensure_ascii=False) + "\n"


def write_or_check(argv: list[str] | None, *, description: str | None, default_path: Path,
                   make: Callable[[], dict[str, Any]], what: str) -> int:
    """The command line of a generated document (this spec, :mod:`service.asyncapi`): write ``make()``
    rendered to PATH, or with ``--check`` exit 1 when PATH differs from it."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("path", nargs="?", type=Path, default=default_path)
    p.add_argument("--check", action="store_true", help=f"exit 1 when the file differs from {what}")
    args = p.parse_args(argv)
    text = render(make())
    if args.check:
        current = args.path.read_text() if args.path.exists() else ""
        if current != text:
            print(f"{args.path} is out of date: run `make openapi`", file=sys.stderr)
            return 1
        return 0
    args.path.parent.mkdir(parents=True, exist_ok=True)
    args.path.write_text(text)
    print(f"wrote {args.path}")
    return 0


def main(argv: list[str] | None = None) -> int:
    return write_or_check(argv, description=__doc__, default_path=DEFAULT_PATH, make=spec, what="the app's spec")


if __name__ == "__main__":
    sys.exit(main())
