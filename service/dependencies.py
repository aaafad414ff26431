"""FastAPI dependencies, as ``Annotated`` aliases: settings, the bearer-token check, the solve runner."""

from __future__ import annotations

import functools
import secrets
from collections.abc import Callable
from typing import Annotated, Any, TypeVar

import anyio
import anyio.to_thread
from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from .errors import SolveTimeout, Unauthorized
from .settings import Settings

__all__ = ["SettingsDep", "SolverDep", "Solver", "require_token", "get_settings"]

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


class Solver:
    """Run a CPU-bound solve in a worker thread so the event loop keeps serving other requests.

    After ``SOLVE_TIMEOUT_S`` the request is answered 504. Python threads cannot be interrupted, so
    the abandoned solve runs to completion in its thread and its result is dropped.
    """

    def __init__(self, timeout_s: float):
        self.timeout_s = timeout_s

    async def __call__(self, fn: Callable[..., T], *args: Any) -> T:
        # move_on_after, not fail_after: a TimeoutError raised by the solve itself must stay a 500.
        with anyio.move_on_after(self.timeout_s):
            return await anyio.to_thread.run_sync(functools.partial(fn, *args), abandon_on_cancel=True)
        raise SolveTimeout(
            f"the solve took longer than {self.timeout_s:g} s (SOLVE_TIMEOUT_S); send fewer rows or raise the limit"
        )


def get_solver(settings: SettingsDep) -> Solver:
    return Solver(settings.solve_timeout_s)


SolverDep = Annotated[Solver, Depends(get_solver)]
