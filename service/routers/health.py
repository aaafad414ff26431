"""GET /healthz (liveness) and GET /readyz (readiness); never behind the bearer token."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request
from fastapi.responses import JSONResponse

from .. import adapter, examples
from ..dependencies import SettingsDep
from ..schemas.health import HealthResponse, ReadyResponse
from ._responses import errors, ok_examples

__all__ = ["router"]

router = APIRouter(tags=["health"])


@router.get("/healthz", operation_id="healthz", summary="Liveness", response_model=HealthResponse,
            responses={**errors(500), **ok_examples(examples.response_examples("health"))})
async def healthz() -> Any:
    """The process answers (no solve, no model load)."""
    return {"status": "ok"}


# HEAD for monitors that probe without a body (curl -I); not a separate operation in the schema.
router.add_api_route("/healthz", healthz, methods=["HEAD"], include_in_schema=False)


@router.get(
    "/readyz",
    operation_id="readyz",
    summary="Readiness",
    response_model=ReadyResponse,
    responses={
        503: {"model": ReadyResponse, "description": "Not ready: `problems` says why."},
        **errors(500),
        **ok_examples(examples.response_examples("ready")),
    },
)
def readyz(settings: SettingsDep, request: Request) -> Any:
    """Ready when the default model loads and the default strategy solves a small torque."""
    # Also not ready while every solver process is busy (MAX_CONCURRENT_SOLVES): a load balancer then
    # sends new work to another worker.
    body = adapter.readiness(settings.default_model)
    slots = request.app.state.solve_slots
    if slots.saturated:
        body["status"] = "not_ready"
        body["problems"].append(
            f"all {slots.limit} solver processes of this worker are busy (MAX_CONCURRENT_SOLVES); "
            "long solves are answered 503 until one is free"
        )
    if body["status"] != "ready":
        return JSONResponse(body, status_code=503)
    return body
