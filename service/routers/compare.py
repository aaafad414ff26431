"""POST /v1/compare — a handful of torques through several strategies."""

from typing import Annotated, Any

from fastapi import APIRouter, Body, Response

from .. import adapter, examples
from ..dependencies import SettingsDep, SolverDep
from ..routing import validated_json_route
from ..schemas.compare import CompareResponse
from ..schemas.requests import RequestSchemas
from ._responses import POST_ERRORS, ok_examples

# No ``from __future__ import annotations``: see service/routers/allocate.py.

__all__ = ["build"]


def build(schemas: RequestSchemas) -> APIRouter:
    """The router, with the compare request of ``schemas`` (built from the strategy registry)."""
    router = APIRouter(prefix="/v1", tags=["allocation"], route_class=validated_json_route("compare"))

    @router.post(
        "/compare",
        operation_id="compare_strategies",
        summary="Run torques through several strategies side by side",
        response_model=CompareResponse,
        responses={**POST_ERRORS, **ok_examples(examples.response_examples("compare"))},
    )
    async def compare(
        request: Annotated[schemas.compare, Body(openapi_examples=examples.COMPARE)],  # type: ignore[name-defined]
        settings: SettingsDep,
        solve: SolverDep,
    ) -> Response:
        """Each strategy entry (default: every strategy, default options) allocates every torque;
        `results[k].allocations[i]` is entry k on torque i, in the same form as POST /v1/allocate."""
        body = await solve(adapter.compare_json, request, settings.default_model)
        return Response(content=body, media_type="application/json")

    return router
