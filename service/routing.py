"""A route class that parses JSON request bodies in a worker thread.

Starlette parses the body with ``json.loads`` on the event loop; for a batch near BODY_LIMIT_BYTES
that is a few hundred milliseconds during which no other request is answered. Routes of this class
parse it in the thread pool instead (FastAPI's documented custom Request/APIRoute pattern).
Validation of the parsed body still runs on the loop; for large batches the compact ``gazes_deg``
form keeps that cheap.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Coroutine
from typing import Any

import anyio.to_thread
from fastapi import Request, Response
from fastapi.routing import APIRoute

__all__ = ["ThreadedJSONRoute"]


class _ThreadedJSONRequest(Request):
    async def json(self) -> Any:
        if not hasattr(self, "_json"):
            body = await self.body()
            # json.loads keeps accepting NaN/Infinity here; the schemas reject non-finite numbers.
            self._json = await anyio.to_thread.run_sync(json.loads, body)
        return self._json


class ThreadedJSONRoute(APIRoute):
    def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
        handler = super().get_route_handler()

        async def route_handler(request: Request) -> Response:
            return await handler(_ThreadedJSONRequest(request.scope, request.receive))

        return route_handler
