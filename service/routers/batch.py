"""POST /v1/allocate/batch — many torques through one ``allocator.allocate_batch`` call."""

from typing import Annotated

from fastapi import APIRouter, Body, Response

from .. import adapter, examples
from ..dependencies import SettingsDep, SolverDep
from ..routing import validated_json_route
from ..schemas.batch import BatchResponse
from ..schemas.requests import RequestSchemas
from ._responses import POST_ERRORS, ok_examples

# No ``from __future__ import annotations``: see service/routers/allocate.py.

__all__ = ["build"]


def build(schemas: RequestSchemas) -> APIRouter:
    """The router, with the request union of ``schemas`` (built from the strategy registry)."""
    router = APIRouter(prefix="/v1", tags=["allocation"], route_class=validated_json_route("batch"))

    @router.post(
        "/allocate/batch",
        operation_id="allocate_batch",
        summary="Allocate many torques with one strategy",
        response_model=BatchResponse,
        responses={**POST_ERRORS, **ok_examples(examples.response_examples("batch"))},
    )
    async def allocate_batch(
        request: Annotated[schemas.batch, Body(openapi_examples=examples.BATCH)],  # type: ignore[name-defined]
        settings: SettingsDep,
        solve: SolverDep,
    ) -> Response:
        """Up to BATCH_LIMIT torques (default 100 000), optional per-row gazes, one strategy and options.
        The answer is compact arrays (`tensions` [[…], …] in the order of `muscles`, `residual_torque`,
        `status`, …), computed by one vectorised library call and serialised off the event loop.
        """
        # Serialised from the arrays (orjson); in a solver process unless the batch is small.
        # BATCH_LIMIT and COST_BUDGET_S were checked on the parsed body, before validation (service.routing).
        body = await solve(adapter.allocate_many_json, request, settings.default_model)
        return Response(content=body, media_type="application/json")

    return router
