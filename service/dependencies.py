"""FastAPI dependencies, as ``Annotated`` aliases: settings, the bearer-token check, the solve runner.

The token is also checked before the body is read, by :class:`service.middleware.TokenMiddleware`;
the dependency here keeps it in the OpenAPI security scheme and guards any route the middleware
does not see."""

from __future__ import annotations

import secrets
import threading
from collections.abc import Callable
from typing import Annotated, Any, TypeVar

import anyio
import anyio.to_thread
from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from .costs import Estimate
from .errors import OverMemoryLimit, ServerBusy, SolveTimeout, Unauthorized, UnsupportedMediaType
from .settings import Settings
from .solver_pool import POOL, SolveKilled, SolveOutOfMemory, SolverPool

__all__ = [
    "SettingsDep",
    "SolverDep",
    "Solver",
    "solver_for",
    "busy",
    "Reservation",
    "SolveSlots",
    "require_token",
    "token_accepted",
    "require_json_body",
    "check_json_content_type",
    "get_settings",
]

T = TypeVar("T")


# Every dependency is ``async def``: FastAPI runs a plain ``def`` dependency in the thread pool, a thread
# hop per dependency per request that cost more than a whole small solve.


async def get_settings(request: Request) -> Settings:
    """The settings the app was created with (``create_app(settings)`` stores them on ``app.state``)."""
    return request.app.state.settings


SettingsDep = Annotated[Settings, Depends(get_settings)]

_bearer = HTTPBearer(
    auto_error=False,
    description="Needed only when the server sets API_TOKEN: send `Authorization: Bearer <API_TOKEN>`.",
)


UNAUTHORIZED_MESSAGE = "this server needs the header 'Authorization: Bearer <API_TOKEN>'; it was missing or wrong"


def token_accepted(settings: Settings, authorization: str | None) -> bool:
    """Whether an ``Authorization`` header value passes (always, when API_TOKEN is unset); the same
    parsing as FastAPI's HTTPBearer, then a constant-time comparison."""
    if settings.api_token is None:
        return True
    scheme, _, given = (authorization or "").partition(" ")
    given = given.strip()
    if not scheme or not given or scheme.lower() != "bearer":
        return False
    return secrets.compare_digest(given.encode(), settings.api_token.get_secret_value().encode())


async def require_token(
    settings: SettingsDep, credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)],
    request: Request,
) -> None:
    """Check the bearer token when API_TOKEN is set (constant-time comparison); otherwise accept."""
    if settings.api_token is None or request.scope.get("state", {}).get("token_checked"):
        return
    expected = settings.api_token.get_secret_value().encode()
    given = credentials.credentials.encode() if credentials is not None else b""
    if credentials is None or not secrets.compare_digest(given, expected):
        raise Unauthorized(UNAUTHORIZED_MESSAGE)


def check_json_content_type(request: Request) -> None:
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


async def require_json_body(request: Request) -> None:
    """The dependency form of :func:`check_json_content_type`."""
    check_json_content_type(request)


class SolveSlots:
    """In-flight solves of one app in solver processes, against MAX_CONCURRENT_SOLVES (thread-safe)."""

    def __init__(self, limit: int) -> None:
        self.lock = threading.Lock()
        self.limit = limit
        self.busy = 0

    def try_acquire(self) -> bool:
        with self.lock:
            if self.busy >= self.limit:
                return False
            self.busy += 1
            return True

    def release(self) -> None:
        with self.lock:
            self.busy -= 1

    @property
    def saturated(self) -> bool:
        return self.busy >= self.limit


class Solver:
    """Run a solve where its estimated cost says (:mod:`service.costs`).

    * Cheap (a single allocation, a small batch: estimated ≤ :data:`service.costs.INLINE_S`): called
      directly on the event loop. It takes microseconds to a millisecond, less than a hop to a thread.
    * Anything longer: in a solver process (:mod:`service.solver_pool`), waited for in a thread. After
      ``SOLVE_TIMEOUT_S`` of solving the process is killed (the core is free within milliseconds) and
      the request is answered 504; a solve that needs more than ``memory_limit_bytes``
      (SOLVER_MEMORY_LIMIT_BYTES) of address space stops with 422 ``over_memory_limit``. At most
      MAX_CONCURRENT_SOLVES of these run per worker; beyond that a request is answered 503 with
      Retry-After at once, and /readyz says not ready. ``reservation``: a slot taken before a large
      body was parsed (:mod:`service.routing`); the solve takes it over and releases it.
    """

    def __init__(self, timeout_s: float, slots: SolveSlots, cost: Estimate | None = None,
                 pool: SolverPool | None = None, memory_limit_bytes: int | None = None,
                 reservation: Reservation | None = None):
        self.timeout_s = timeout_s
        self.slots = slots
        self.cost = cost
        self.pool = pool if pool is not None else POOL
        self.memory_limit_bytes = memory_limit_bytes
        self.reservation = reservation

    async def __call__(self, fn: Callable[..., T], *args: Any) -> T:
        res = self.reservation
        if self.cost is not None and self.cost.inline:
            if res is not None:
                res.release()
            return fn(*args)
        if res is not None and res.held:
            res.held = False  # this solve owns the slot now and releases it below
        elif not self.slots.try_acquire():
            raise busy(self.slots)
        try:
            return await anyio.to_thread.run_sync(self.pool.run, fn, args, self.timeout_s, self.memory_limit_bytes)
        except SolveKilled:
            raise SolveTimeout(
                f"the solve took longer than {self.timeout_s:g} s (SOLVE_TIMEOUT_S) and was stopped; "
                "send fewer rows or raise the limit"
            ) from None
        except SolveOutOfMemory as exc:
            limit = self.memory_limit_bytes or 0
            how = (f" (its process ended by {exc.args[1]} when an allocation failed)" if len(exc.args) > 1 else "")
            raise OverMemoryLimit(
                "body", f"the solve needed more than {limit / 2**20:.4g} MiB of memory (SOLVER_MEMORY_LIMIT_BYTES) "
                f"and was stopped{how}; send fewer rows, fewer muscles or another method", kind="over_memory_limit",
            ) from None
        finally:
            self.slots.release()


class Reservation:
    """A solve slot taken for a request before its body is parsed; ``release`` frees it unless a
    :class:`Solver` took it over (then the solve frees it)."""

    def __init__(self, slots: SolveSlots) -> None:
        self.slots = slots
        self.held = True

    def release(self) -> None:
        if self.held:
            self.held = False
            self.slots.release()


def busy(slots: SolveSlots) -> ServerBusy:
    """The 503 of a request that finds every solver process of the worker busy."""
    return ServerBusy(
        f"all {slots.limit} solver processes of this worker are busy (MAX_CONCURRENT_SOLVES); try again later"
    )


def solver_for(request: Any, cost: Estimate | None, reservation: Reservation | None = None) -> Solver:
    """The :class:`Solver` of a request of ``request.app`` with its estimate."""
    settings = request.app.state.settings
    return Solver(settings.solve_timeout_s, request.app.state.solve_slots, cost,
                  memory_limit_bytes=settings.solver_memory_limit, reservation=reservation)


async def get_solver(settings: SettingsDep, request: Request) -> Solver:
    return solver_for(request, getattr(request.state, "cost", None), getattr(request.state, "reservation", None))


SolverDep = Annotated[Solver, Depends(get_solver)]
