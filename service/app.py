"""The app factory: ``uvicorn service.app:create_app --factory`` (what ``make serve`` runs).

To serve a new router, add its module's ``router`` to :data:`V1_ROUTERS` (behind the optional bearer
token) or :data:`PUBLIC_ROUTERS` (open, like the health checks); a router whose requests name a
strategy is listed by its ``build`` function, which takes the app's request schemas (generated from
the library's strategy registry when the app is created, :mod:`service.schemas.requests`). The app
keeps no state between requests beyond its settings, so several uvicorn workers can serve it side by
side.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager

from fastapi import APIRouter, Depends, FastAPI
from fastapi.middleware.cors import CORSMiddleware

import allocator
from allocator.solvers import kernel_report, warm_up

from .dependencies import SolveSlots, require_json_body, require_token
from .errors import install_error_handlers
from . import openapi_document
from .middleware import BodyLimitMiddleware, InternalErrorMiddleware, TokenMiddleware
from .routers import allocate, batch, compare, docs, health, hold, model, recording, sequence, stream, strategies
from .schemas.requests import RequestSchemas, request_schemas
from ._memory import fix_mmap_threshold
from .settings import Settings
from .solver_pool import POOL

__all__ = ["create_app", "V1_ROUTERS", "PUBLIC_ROUTERS", "v1_routers"]

#: Start-up messages go where uvicorn's own go (its "uvicorn.error" logger is the server log).
log = logging.getLogger("uvicorn.error")

#: Routers under /v1 (or the functions that build them from the app's request schemas); each request
#: needs ``Authorization: Bearer <API_TOKEN>`` when API_TOKEN is set.
V1_ROUTERS: tuple[APIRouter | Callable[[RequestSchemas], APIRouter], ...] = (
    allocate.build,
    batch.build,
    compare.build,
    strategies.router,
    model.router,
    hold.build,
    sequence.build,
    recording.build,
)
#: Routers served without the token.
PUBLIC_ROUTERS: tuple[APIRouter, ...] = (health.router,)

DESCRIPTION = """\
Force allocation for the six extraocular muscles (LR, MR, SR, IR, SO, IO) after Kim, Imran & Yi,
IEEE Access 2020: a torque **T = G F** with one-way muscle forces **F ≥ 0**.

**Units**: mm, N, N·mm, degrees, ms. **Frame**: head-fixed, origin at the globe centre, x temporal
(right eye), y anterior, z superior; torque components by the right-hand rule: +x elevation,
+y extorsion, +z adduction for a right eye (a left eye uses the same axes: +y is then intorsion and +z
abduction). Per-muscle quantities are objects keyed by muscle name; torques are `[x, y, z]`.

**Limits**: each torque component within ±1000 N·mm; gaze within ±50° (each Fick angle, or the
rotation angle of an explicit rotation); batches of at most BATCH_LIMIT rows; bodies of at most
BODY_LIMIT_BYTES. Errors share one JSON body (`error`, `message`, `detail[]` with field paths).
"""

TAGS = [
    {"name": "allocation", "description": "Torques → muscle tensions."},
    {"name": "reference", "description": "Strategies, options and the eye model."},
    {"name": "health", "description": "Liveness and readiness (no token needed)."},
]


def v1_routers(schemas: RequestSchemas) -> tuple[APIRouter, ...]:
    """:data:`V1_ROUTERS` as routers, built with ``schemas``."""
    return tuple(r if isinstance(r, APIRouter) else r(schemas) for r in V1_ROUTERS)


@asynccontextmanager
async def _lifespan(app: FastAPI) -> AsyncIterator[None]:
    # A solver process ready before the first long request (not awaited: the server answers at once).
    POOL.warm_in_background()
    # The compiled kernels loaded (or, on a machine's first start, compiled) before the first request:
    # awaited, so that no request pays for it; in a thread, so that the event loop is free meanwhile.
    # Where they came from (loaded from which cache, compiled, or in memory on a read-only install
    # with nowhere to write: allocator._compiled.cache_plan) is part of the line.
    log.info("loading the compiled kernels (a first start on this machine compiles them: 10-30 s)")
    seconds = await asyncio.to_thread(warm_up)
    log.info("compiled kernels ready in %.2f s (%s)", seconds, kernel_report())
    yield


def create_app(settings: Settings | None = None) -> FastAPI:
    """Build the service. ``settings`` default: read from the environment (see :class:`Settings`).
    The request schemas are generated from the library's strategy registry as it is now."""
    settings = settings if settings is not None else Settings()
    fix_mmap_threshold()  # a big request's buffers go back to the system when freed (service._memory)
    schemas = request_schemas()
    app = FastAPI(
        lifespan=_lifespan,
        title="Eye-muscle force allocator",
        version=allocator.__version__,
        description=DESCRIPTION,
        openapi_tags=TAGS,
        separate_input_output_schemas=False,
        docs_url=None,  # Swagger UI and ReDoc come from routers/docs.py, without a CDN
        redoc_url=None,
    )
    app.state.settings = settings
    app.state.solve_slots = SolveSlots(settings.max_concurrent_solves)
    app.state.request_schemas = schemas
    openapi_document.install(app)
    docs.install(app)
    for router in PUBLIC_ROUTERS:
        app.include_router(router)
    for router in v1_routers(schemas):
        # The token first: a client without it learns nothing about what the endpoint accepts.
        app.include_router(router, dependencies=[Depends(require_token), Depends(require_json_body)])
    # WebSocket: the token is checked in the handshake by the route itself (see routers/stream.py).
    app.include_router(stream.router)
    app.include_router(stream.fallback)  # any other WebSocket path: 403 with the error body
    install_error_handlers(app)
    # Each add_middleware wraps the previous ones: the last added runs first.
    app.add_middleware(BodyLimitMiddleware, limit=settings.body_limit_bytes)
    app.add_middleware(TokenMiddleware, settings=settings)
    app.add_middleware(InternalErrorMiddleware)
    if settings.cors_origins:
        # Added last, so outermost: even a 413 from the body limit or a 500 carries the CORS headers.
        app.add_middleware(
            CORSMiddleware,
            allow_origins=settings.cors_origins,
            allow_methods=["GET", "HEAD", "POST"],
            allow_headers=["Authorization", "Content-Type"],
        )
    return app
