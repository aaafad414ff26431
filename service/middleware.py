"""ASGI middleware: request-body size limit (413 before the app parses anything)."""

from __future__ import annotations

import json

import anyio
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from .errors import error_body

__all__ = ["BodyLimitMiddleware", "DRAIN_LIMIT_BYTES", "DRAIN_TIMEOUT_S"]

#: Most bytes of a refused body read and dropped before the 413 is sent. Closing the connection with
#: unread data makes the kernel reset it, and a client still writing its body then sees a connection
#: error instead of the 413 that says why; beyond this much the server stops reading and closes anyway.
DRAIN_LIMIT_BYTES = 64 * 1024 * 1024
#: Longest time spent draining a refused body (a client may declare more than it sends), s.
DRAIN_TIMEOUT_S = 10.0


class BodyLimitMiddleware:
    """Reject request bodies larger than ``limit`` bytes with 413.

    A declared ``Content-Length`` over the limit is refused without passing the body on; a body without
    one (chunked) is read up to the limit and refused as soon as it exceeds it. An accepted body is
    buffered here and replayed to the app, so the app never sees more than ``limit`` bytes. The rest of
    a refused body (up to :data:`DRAIN_LIMIT_BYTES`) is read and dropped first, so that the client
    reliably receives the 413.
    """

    def __init__(self, app: ASGIApp, limit: int):
        self.app = app
        self.limit = limit

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope["method"] in ("GET", "HEAD", "OPTIONS", "DELETE"):
            await self.app(scope, receive, send)
            return
        declared = dict(scope.get("headers") or ()).get(b"content-length")
        if declared is not None:
            if not declared.isdigit():
                await self._reject(send, 400, "bad_request", "the Content-Length header is not a number")
                return
            if int(declared) > self.limit:
                if int(declared) <= DRAIN_LIMIT_BYTES:
                    await _drain(receive, DRAIN_LIMIT_BYTES)
                await self._too_large(send, int(declared))
                return
        chunks: list[bytes] = []
        size = 0
        while True:
            message = await receive()
            if message["type"] != "http.request":  # client went away: let the app see the disconnect
                await self.app(scope, _replay([message], receive), send)
                return
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.limit:
                if message.get("more_body", False):
                    await _drain(receive, DRAIN_LIMIT_BYTES - size)
                await self._too_large(send, None)
                return
            chunks.append(chunk)
            if not message.get("more_body", False):
                break
        body = {"type": "http.request", "body": b"".join(chunks), "more_body": False}
        await self.app(scope, _replay([body], receive), send)

    async def _too_large(self, send: Send, declared: int | None) -> None:
        size = f"{declared} bytes" if declared is not None else "more than that"
        await self._reject(
            send, 413, "body_too_large",
            f"the request body is {size}; this server accepts at most {self.limit} bytes (BODY_LIMIT_BYTES)",
        )

    @staticmethod
    async def _reject(send: Send, status: int, error: str, message: str) -> None:
        payload = json.dumps(error_body(error, message)).encode()
        await send({
            "type": "http.response.start",
            "status": status,
            "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(payload)).encode()),
                        (b"connection", b"close")],
        })
        await send({"type": "http.response.body", "body": payload})


async def _drain(receive: Receive, budget: int) -> None:
    """Read and drop request-body messages until the body ends, ``budget`` bytes or DRAIN_TIMEOUT_S pass."""
    with anyio.move_on_after(DRAIN_TIMEOUT_S):
        while budget > 0:
            message = await receive()
            if message["type"] != "http.request" or not message.get("more_body", False):
                return
            budget -= len(message.get("body", b""))


def _replay(messages: list[Message], receive: Receive) -> Receive:
    pending = list(messages)

    async def replay() -> Message:
        if pending:
            return pending.pop(0)
        return await receive()

    return replay
