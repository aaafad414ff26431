"""FastAPI dependencies, as ``Annotated`` aliases: settings, the bearer-token check, the solve runner."""

from __future__ import annotations

import secrets
import threading
from collections.abc import Callable
from typing import Annotated, Any, TypeVar

import anyio
import anyio.to_thread
from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from .errors import ServerBusy, SolveTimeout, Unauthorized, UnsupportedMediaType
from .settings import Settings

__all__ = [
    "SettingsDep",
    "SolverDep",
    "Solver",
    "AbandonedSolves",
    "MAX_ABANDONED_SOLVES",
    "require_token",
    "require_json_body",
    "get_settings",
]

#: Most abandoned solves (answered 504, still running in their threads) per worker process before new
#: solves are refused with 503. Each holds a CPU until it ends; clients retrying a slow request would
#: otherwise pile them up until every request times out.
MAX_ABANDONED_SOLVES = 4

T = TypeVar("T")


def get_settings(request: Request) -> Settings:
    """The settings the app was created with (``create_app(settings)`` stores them on ``app.state``)."""
    return request.app.state.settings


SettingsDep = Annotated[Settings, Depends(get_settings)]

_bearer = HTTPBearer(
    auto_error=False,
    description="Needed only when the server sets API_TOKEN: send `Authorization: Bearer <API_TOKEN>`.",
)


def require_token(
    settings: SettingsDep, credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)]
) -> None:
    """Check the bearer token when API_TOKEN is set (constant-time comparison); otherwise accept."""
    if settings.api_token is None:
        return
    expected = settings.api_token.get_secret_value().encode()
    given = credentials.credentials.encode() if credentials is not None else b""
    if credentials is None or not secrets.compare_digest(given, expected):
        raise Unauthorized("this server needs the header 'Authorization: Bearer <API_TOKEN>'; it was missing or wrong")


def require_json_body(request: Request) -> None:
    """Refuse (415) a request body declared as anything but JSON (``application/json`` or
    ``application/*+json``; no Content-Type is read as JSON too).

    FastAPI would hand such a body to validation as raw bytes, and the client would read "must be a
    JSON object" for a body that may well be one, sent as ``curl -d``'s default form encoding.
    """
    if request.method not in ("POST", "PUT", "PATCH"):
        return
    declared = request.headers.get("content-type", "")
    media = declared.split(";", 1)[0].strip().lower()
    if not media or media == "application/json" or (media.startswith("application/") and media.endswith("+json")):
        return
    raise UnsupportedMediaType(
        f"the request body is declared as {declared[:80]!r}; send JSON with the header 'Content-Type: application/json'"
    )


class AbandonedSolves:
    """How many solves of one app were answered 504 and still run in their threads (thread-safe)."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.count = 0


class _Job:
    __slots__ = ("abandoned", "done")

    def __init__(self) -> None:
        self.abandoned = self.done = False


class Solver:
    """Run a CPU-bound solve in a worker thread so the event loop keeps serving other requests.

    After ``SOLVE_TIMEOUT_S`` the request is answered 504. Python threads cannot be interrupted, so
    the abandoned solve runs to completion in its thread and its result is dropped. While
    :data:`MAX_ABANDONED_SOLVES` of them still run, new solves are answered 503 at once.
    """

    def __init__(self, timeout_s: float, abandoned: AbandonedSolves | None = None):
        self.timeout_s = timeout_s
        self.abandoned = abandoned if abandoned is not None else AbandonedSolves()

    async def __call__(self, fn: Callable[..., T], *args: Any) -> T:
        ab, job = self.abandoned, _Job()
        if ab.count >= MAX_ABANDONED_SOLVES:
            raise ServerBusy(
                f"{ab.count} earlier solves that exceeded SOLVE_TIMEOUT_S ({self.timeout_s:g} s) are still running "
                "on this worker; try again later, with fewer rows"
            )

        def run() -> T:
            try:
                return fn(*args)
            finally:
                with ab.lock:
                    job.done = True
                    if job.abandoned:
                        ab.count -= 1

        # move_on_after, not fail_after: a TimeoutError raised by the solve itself must stay a 500.
        with anyio.move_on_after(self.timeout_s):
            return await anyio.to_thread.run_sync(run, abandon_on_cancel=True)
        with ab.lock:
            if not job.done:
                job.abandoned = True
                ab.count += 1
        raise SolveTimeout(
            f"the solve took longer than {self.timeout_s:g} s (SOLVE_TIMEOUT_S); send fewer rows or raise the limit"
        )


def get_solver(settings: SettingsDep, request: Request) -> Solver:
    return Solver(settings.solve_timeout_s, request.app.state.abandoned_solves)


SolverDep = Annotated[Solver, Depends(get_solver)]
