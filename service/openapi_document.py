"""The OpenAPI document as the app serves it: what FastAPI's generator leaves out or drops (servers,
license, the real security rule, the examples with their nulls), installed on the app by
:func:`install`.

Kept apart from :mod:`service.openapi` (the writer, ``python -m service.openapi``, which builds an
app to read its document) so that the app imports this and nothing it imports imports the app
(``tests/test_import_cycles.py``).
"""

from __future__ import annotations

import copy
from typing import Any

__all__ = ["SERVERS", "OPTIONAL_BEARER", "finish", "restore_examples", "install"]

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
