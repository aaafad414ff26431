"""ASGI middleware: the bearer token before the body is read (401), the request-body size limit (413
before the app parses anything), and internal errors as a JSON 500 that closes the connection.

Order, outermost first (``service.app``): CORS → :class:`InternalErrorMiddleware` →
:class:`TokenMiddleware` → :class:`BodyLimitMiddleware` → the app; so every answer, a 500 included,
carries the CORS headers, and an unauthenticated client cannot make the server read its body.
"""

from __future__ import annotations

import json
import logging
import uuid
from typing import Any

import anyio
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from .dependencies import UNAUTHORIZED_MESSAGE, token_accepted
from .errors import error_body

__all__ = ["BodyLimitMiddleware", "TokenMiddleware", "InternalErrorMiddleware", "DRAIN_LIMIT_BYTES",
           "DRAIN_TIMEOUT_S"]

log = logging.getLogger("service.errors")

#: Most bytes of a refused body read and dropped before the 413 is sent. Closing the connection with
#: unread data makes the kernel reset it, and a client still writing its body then sees a connection
#: error instead of the 413 that says why; beyond this much the server stops reading and closes anyway.
DRAIN_LIMIT_BYTES = 64 * 1024 * 1024
#: Most bytes of an unauthenticated request's body read and dropped before the 401.
UNAUTHORIZED_DRAIN_BYTES = 1024 * 1024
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
        await _send_error(send, status, error_body(error, message))


async def _send_error(send: Send, status: int, body: dict, extra: list[tuple[bytes, bytes]] = ()) -> None:
    """A JSON error answer that closes the connection (the request's body may be unread)."""
    payload = json.dumps(body).encode()
    await send({
        "type": "http.response.start",
        "status": status,
        "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(payload)).encode()),
                    (b"connection", b"close"), *extra],
    })
    await send({"type": "http.response.body", "body": payload})


class TokenMiddleware:
    """With API_TOKEN set, answer 401 to a /v1 request without the right bearer token before its body is
    read (and before the body limit, so not even its size is looked at). WebSocket routes check the
    token in their handshake themselves."""

    def __init__(self, app: ASGIApp, settings: Any):
        self.app = app
        self.settings = settings

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if (scope["type"] != "http" or self.settings.api_token is None or scope["method"] == "OPTIONS"
                or not scope["path"].startswith("/v1")):
            await self.app(scope, receive, send)
            return
        authorization = None
        for k, v in scope.get("headers") or ():
            if k == b"authorization":
                authorization = v.decode("latin-1")
                break
        if token_accepted(self.settings, authorization):
            scope.setdefault("state", {})["token_checked"] = True  # require_token need not compare again
            await self.app(scope, receive, send)
            return
        # Read (not parse) at most a little of the body, so a client still sending sees the 401 rather
        # than a reset connection; a larger body is cut off by the close.
        await _drain(receive, UNAUTHORIZED_DRAIN_BYTES)
        await _send_error(send, 401, error_body("unauthorized", UNAUTHORIZED_MESSAGE),
                          [(b"www-authenticate", b"Bearer")])


class InternalErrorMiddleware:
    """An exception no handler took becomes a JSON 500 with an error id (logged with the traceback) and
    ``Connection: close``; it is not re-raised, so the server does not drop the connection unannounced
    (a kept-alive client's next request would fail)."""

    def __init__(self, app: ASGIApp):
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        started = False

        async def tracking_send(message: Message) -> None:
            nonlocal started
            if message["type"] == "http.response.start":
                started = True
            await send(message)

        try:
            await self.app(scope, receive, tracking_send)
        except Exception as exc:
            if started:  # too late for a 500; the server closes the connection
                raise
            error_id = uuid.uuid4().hex
            log.error("error_id=%s %s %s failed", error_id, scope.get("method"), scope.get("path"), exc_info=exc)
            await _send_error(send, 500, error_body(
                "internal_error", f"internal error {error_id}; the server log has the details", error_id=error_id))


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
