"""What the app's OpenAPI document adds to FastAPI's (servers, optional security, examples), and the
entry point that writes or checks it: ``python -m service.openapi [--check] [PATH]``
(:mod:`service.openapi_export`, which sits above the app: the app imports this module).

``make openapi`` writes the response examples (``python -m service.examples`` →
``service/openapi_examples/*.json``) and then ``openapi/openapi.json``, which embeds them; the tests fail when
that file differs from what the app serves at /openapi.json.
"""

from __future__ import annotations

import copy
import sys
from pathlib import Path
from typing import Any

DEFAULT_PATH = Path(__file__).resolve().parent.parent / "openapi" / "openapi.json"

#: Where clients send requests. The first, relative to the document, is the server that serves it
#: (what Swagger UI uses); the second is ``make serve``'s default address, for generated clients.
SERVERS = [
    {"url": "/", "description": "The server this document was fetched from."},
    {"url": "http://127.0.0.1:8000", "description": "`make serve` with its defaults (HOST=127.0.0.1, PORT=8000)."},
]

#: The token rule as OpenAPI states it: either no credentials ({}) or the bearer token. A server with
#: API_TOKEN set refuses the first (401); one without it accepts both.
OPTIONAL_BEARER = "HTTPBearer"


def finish(doc: dict[str, Any]) -> dict[str, Any]:
    """What FastAPI's generator leaves out, added to ``doc`` in place (idempotent): the servers, a
    license, and security stated as the real rule. FastAPI writes the optional bearer token of the /v1
    operations as always required; here the document's default is ``[{}, {HTTPBearer: []}]`` (no
    credentials, or the token: it is needed only when API_TOKEN is set), which those operations
    inherit, and an operation with no security requirement (the health checks) says so, ``security:
    []``. (Inherited rather than repeated per operation: openapi-python-client 0.29 makes every
    operation with its own security demand an ``AuthenticatedClient``, even with ``{}`` in it.)"""
    doc.setdefault("servers", SERVERS)
    doc.get("info", {}).setdefault("license", {"name": "MIT", "identifier": "MIT"})
    optional = [{}, {OPTIONAL_BEARER: []}]
    for ops in doc.get("paths", {}).values():
        for op in ops.values():
            security = op.get("security")
            if security is None:
                op["security"] = []
            elif security in ([{OPTIONAL_BEARER: []}], optional):
                del op["security"]  # the document's default below
                doc["security"] = optional
    return doc


def restore_examples(doc: dict[str, Any]) -> dict[str, Any]:
    """Put every endpoint's request and response examples (:data:`service.examples.ENDPOINTS`) into
    ``doc`` as they are. FastAPI's generator drops every null from the whole document
    (``exclude_none``), examples included, so a response example loses the fields whose value is null
    (``gaze``, ``certificate``…) and no longer validates against its own schema, while the live server
    sends them. (An endpoint missing from ENDPOINTS with such an example fails
    tests/service/test_spec_properties.py.)"""
    from . import examples

    for name, (method, path, requests) in examples.ENDPOINTS.items():
        op = doc.get("paths", {}).get(path, {}).get(method.lower())
        if op is None:
            continue
        ok = op.get("responses", {}).get("200", {}).get("content", {}).get("application/json")
        if ok is not None and "examples" in ok:
            ok["examples"] = copy.deepcopy(examples.response_examples(name))
        body = op.get("requestBody", {}).get("content", {}).get("application/json")
        if requests and body is not None and "examples" in body:
            body["examples"] = copy.deepcopy(requests)
    return doc


def install(app: Any) -> None:
    """Serve :func:`finish`'s document, with :func:`restore_examples`, at the app's /openapi.json
    (wraps ``app.openapi``, which caches the document)."""
    generate = app.openapi

    def openapi() -> dict[str, Any]:
        doc = generate()
        if "servers" not in doc:  # the first call: FastAPI generated it just now
            finish(restore_examples(doc))
        return doc

    app.openapi = openapi


if __name__ == "__main__":  # `python -m service.openapi` (make openapi): the writer, above the app
    from service.openapi_export import main

    sys.exit(main())
