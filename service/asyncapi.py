"""Write (or check) the AsyncAPI document of WebSocket /v1/stream: ``python -m service.asyncapi [--check] [PATH]``.

``make openapi`` writes it to ``openapi/asyncapi.json`` after ``openapi/openapi.json``; the message
payloads are :mod:`service.schemas.stream`'s models, and every schema they use that the OpenAPI document
also has (gazes, the inline eye model, …) is that document's component, unchanged, under the same name.
tests/service/test_asyncapi.py fails when the file is stale, and checks the messages against what a real
server sends.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from .openapi import render, spec, write_or_check

__all__ = ["DEFAULT_PATH", "document", "render", "main"]

DEFAULT_PATH = Path(__file__).resolve().parent.parent / "openapi" / "asyncapi.json"
REF = "#/components/schemas/{model}"

DESCRIPTION = """\
One WebSocket connection carries a session of JSON text messages, each answered in order: an optional
`config` (strategy, options, model, eye, error policy, as in POST /v1/allocate/batch), then samples
`{torque, gaze}` and blocks `{torques, gazes_deg}` (at most 1000 rows), and `{type: close}`. Each answer
carries `seq`, the index of the message it answers (from 0), and the message's `id`. A config with
`temporal` options (as POST /v1/allocate/sequence) and/or `dt_s` makes the session a causal sequence:
samples carry `time_s` (blocks `times_s`) unless `dt_s` was given, each answer continues from the last
forces of the previous one and carries `limits` and `switched`, and `{type: reset}` forgets the state
(a message answered with an error leaves the state as it was). A bad message is
answered with an `error` message and the stream goes on, unless the config set `close_on_error` (then
the server closes with code 1007). Units: torques N·mm in the head frame ([x, y, z]: +x elevation,
+y extorsion, +z adduction for a right eye), gazes degrees, tensions N. docs/streaming.md has a client.
"""


def _summary(model: type) -> str:
    return (model.__doc__ or model.__name__).strip().split("\n\n")[0].replace("\n", " ")


def document(openapi: dict[str, Any] | None = None) -> dict[str, Any]:
    """The AsyncAPI 3.0 document; ``openapi``: the OpenAPI document whose components it shares
    (default: the app's, :func:`service.openapi.spec`)."""
    from pydantic.json_schema import models_json_schema

    import allocator

    from .schemas.stream import CLIENT_MESSAGES, SERVER_MESSAGES

    openapi = spec() if openapi is None else openapi
    shared = openapi["components"]["schemas"]
    models = {**CLIENT_MESSAGES, **SERVER_MESSAGES}
    _, defs = models_json_schema([(m, "validation") for m in models.values()], ref_template=REF)
    schemas = {name: shared.get(name, s) for name, s in sorted(defs.get("$defs", {}).items())}
    messages = {
        name: {
            "name": name,
            "title": model.__name__,
            "summary": _summary(model),
            "contentType": "application/json",
            "payload": {"$ref": REF.format(model=model.__name__)},
        }
        for name, model in models.items()
    }
    channel_ref = {"$ref": "#/channels/stream"}
    return {
        "asyncapi": "3.0.0",
        "info": {
            "title": f"{openapi['info']['title']}: WebSocket stream",
            "version": allocator.__version__,
            "description": DESCRIPTION,
            "license": {"name": "MIT"},
        },
        "defaultContentType": "application/json",
        "servers": {
            "local": {
                "host": "127.0.0.1:8000",
                "protocol": "ws",
                "description": "`make serve` with its defaults (HOST=127.0.0.1, PORT=8000); any server of the "
                               "HTTP API serves the stream at the same address (wss behind TLS).",
                "security": [{"$ref": "#/components/securitySchemes/bearer"}],
            },
        },
        "channels": {
            "stream": {
                "address": "/v1/stream",
                "title": "Sample stream",
                "description": "The session's messages, both ways (JSON text frames; binary frames are read as "
                               "UTF-8 JSON too).",
                "messages": {name: {"$ref": f"#/components/messages/{name}"} for name in models},
            },
        },
        "operations": {
            "allocate": {
                "action": "receive",
                "channel": channel_ref,
                "title": "Allocate a stream of samples",
                "summary": "The server receives the client's messages and answers each one, in order.",
                "messages": [{"$ref": f"#/channels/stream/messages/{n}"} for n in CLIENT_MESSAGES],
                "reply": {
                    "channel": channel_ref,
                    "messages": [{"$ref": f"#/channels/stream/messages/{n}"} for n in SERVER_MESSAGES],
                },
            },
        },
        "components": {
            "schemas": schemas,
            "messages": messages,
            "securitySchemes": {
                "bearer": {
                    "type": "http",
                    "scheme": "bearer",
                    "description": "Needed only when the server sets API_TOKEN: the handshake carries "
                                   "`Authorization: Bearer <API_TOKEN>` (else a 401 with the HTTP error body).",
                },
            },
        },
    }


def main(argv: list[str] | None = None) -> int:
    return write_or_check(argv, description=__doc__, default_path=DEFAULT_PATH, make=document,
                          what="the generated document")


if __name__ == "__main__":
    sys.exit(main())
