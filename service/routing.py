"""A route class for the POST endpoints: parse, check the cheap limits, validate, in that order, and
off the event loop when the body is large.

FastAPI would parse the body with ``json.loads`` and validate it on the event loop: for a 16 MiB
batch of bad rows that froze every other request for half a minute, and a valid batch above
BATCH_LIMIT was validated completely before the limit was looked at. Routes of this class instead:

1. parse the body with pydantic-core's JSON parser (NaN/Infinity are parsed and then refused by the
   schemas, as before; no Content-Type is read as JSON);
2. check the cheap limits on the parsed value (row count, muscle count, method × rows against
   COST_BUDGET_S; :mod:`service.costs`), which reads lengths only;
3. validate with the route's own request schema (FastAPI's body field, so the published OpenAPI
   schema and the error format are unchanged) and hand FastAPI the validated model, which it accepts
   as is.

Bodies above :data:`INLINE_BODY_BYTES` first take a solver slot (MAX_CONCURRENT_SOLVES): when every
one is busy the request is answered 503 at once, before its parse and validation; then they go
through 1–3 in a worker thread, one large body at a time per app (pydantic-core holds the GIL while
it parses and validates, so two at once would starve the event loop twice as long), and are solved
in a solver process. Small ones (every single allocation) stay on the loop, where a thread hop
would cost more than the work. The estimate is put on ``request.state.cost`` for
:class:`~service.dependencies.Solver`.
"""

from __future__ import annotations

import inspect
import re
from collections.abc import Callable, Coroutine
from typing import Any

import anyio.to_thread
from fastapi import Request, Response
from fastapi.exceptions import RequestValidationError
from fastapi.routing import APIRoute
from pydantic_core import from_json

from ._memory import trim_heap
from .costs import Estimate, estimate
from .dependencies import Reservation, busy, check_json_content_type, require_json_body, require_token, solver_for

__all__ = ["ValidatedJSONRoute", "validated_json_route", "INLINE_BODY_BYTES", "parse_json"]

#: Bodies up to this size are parsed and validated on the event loop (a single allocation is ~100 bytes;
#: 64 KiB is well under a millisecond of work), larger ones in a worker thread.
INLINE_BODY_BYTES = 64 * 1024

_POSITION = re.compile(r" at line (\d+) column (\d+)$")
#: pydantic-core's parser messages → the sentence a client reads after "the request body is not valid JSON: ".
_REASONS = {
    "recursion limit exceeded": "it nests arrays and objects too deeply to parse (requests of this API nest "
                                "at most 5 levels)",
    "invalid unicode code point": "it is not UTF-8 encoded text (JSON must be UTF-8)",
    "number out of range": "a number is out of range (integers of more than 4300 digits are not parsed; "
                           "every number of this API is a float within a few thousand)",
}


def _character(body: bytes, line: int, column: int) -> int:
    start = 0
    for _ in range(line - 1):
        start = body.index(b"\n", start) + 1
    return start + max(0, column - 1)


def parse_json(body: bytes) -> Any:
    """JSON text → Python value, or :class:`RequestValidationError` with the reason and the character."""
    try:
        return from_json(body, allow_inf_nan=True)
    except ValueError as exc:
        text = str(exc)
        m = _POSITION.search(text)
        reason = text[: m.start()] if m else text
        pos: int | str = "?"
        if m:
            try:
                pos = _character(body, int(m.group(1)), int(m.group(2)))
            except ValueError:
                pass
        reason = _REASONS.get(reason, reason)
        try:
            body.decode("utf-8")  # only on this error path: the parser's message does not say it
        except UnicodeDecodeError as bad:
            reason, pos = _REASONS["invalid unicode code point"], bad.start
        raise RequestValidationError(
            [{"type": "json_invalid", "loc": ("body", pos), "msg": "JSON decode error", "input": {},
              "ctx": {"error": reason}}]
        ) from None


def _large_body_lock(app: Any) -> anyio.Lock:
    """The app's lock that lets one large body at a time be parsed and validated."""
    lock = getattr(app.state, "large_body_lock", None)
    if lock is None:
        lock = app.state.large_body_lock = anyio.Lock()
    return lock


class _ValidatedRequest(Request):
    """A request whose ``json()`` is the already validated body model."""

    validated: Any

    async def json(self) -> Any:
        return self.validated


class ValidatedJSONRoute(APIRoute):
    """See the module docstring. ``cost_kind`` names the route for :func:`service.costs.estimate`."""

    cost_kind = "allocate"

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        # No Content-Type is read as JSON (curl --data-binary, many scripts); others get 415 first.
        kwargs["strict_content_type"] = False
        super().__init__(*args, **kwargs)
        # The direct call: an endpoint ``(request, settings, solve)`` whose only other dependencies are
        # the token and Content-Type checks, both already done (TokenMiddleware, route_handler), is
        # called with its arguments built here. FastAPI's dependency resolution costs more per request
        # than a small solve. Any other dependency keeps FastAPI's own handler.
        params = set(inspect.signature(self.endpoint).parameters)
        self._direct = (params == {"request", "settings", "solve"}
                        and inspect.iscoroutinefunction(self.endpoint)
                        and all(d.dependency in (require_token, require_json_body) for d in self.dependencies))

    def _prepare(self, body: bytes, settings: Any) -> tuple[Any, Estimate]:
        data = parse_json(body)
        cost = estimate(self.cost_kind, data, batch_limit=settings.batch_limit, budget_s=settings.cost_budget_s,
                        memory_budget_bytes=settings.memory_budget_bytes)
        assert self.body_field is not None
        value, errors = self.body_field.validate(data, {}, loc=("body",))
        if errors:
            raise RequestValidationError(errors)
        return value, cost

    def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
        handler = super().get_route_handler()

        async def route_handler(request: Request) -> Response:
            check_json_content_type(request)  # 415 before anything is parsed
            body = await request.body()
            if not body:  # FastAPI answers "the request body is required"
                return await handler(request)
            settings = request.app.state.settings
            reservation = None
            if len(body) <= INLINE_BODY_BYTES:
                value, cost = self._prepare(body, settings)
            else:
                slots = request.app.state.solve_slots
                if not slots.try_acquire():
                    raise busy(slots)  # before spending anything on the body
                reservation = Reservation(slots)
                try:
                    async with _large_body_lock(request.app):
                        value, cost = await anyio.to_thread.run_sync(self._prepare, body, settings)
                except BaseException:
                    reservation.release()
                    raise
            request.state.cost = cost
            request.state.reservation = reservation
            try:
                if self._direct:
                    solver = solver_for(request, cost, reservation)
                    return await self.endpoint(request=value, settings=settings, solve=solver)
                out = _ValidatedRequest(request.scope, request.receive)
                out._body = body
                out.validated = value
                return await handler(out)
            finally:
                if reservation is not None:
                    reservation.release()  # no-op when the solve took it over
                    # The parsed body (Python lists, ~0.5 KB a row) is freed now; hand the pages back
                    # to the system, so a big request leaves the server's memory where it was.
                    await anyio.to_thread.run_sync(trim_heap)

        return route_handler


def validated_json_route(kind: str) -> type[ValidatedJSONRoute]:
    """The route class for a POST endpoint whose cost is estimated as ``kind`` (allocate, batch, compare, hold)."""
    return type(f"ValidatedJSONRoute_{kind}", (ValidatedJSONRoute,), {"cost_kind": kind})
