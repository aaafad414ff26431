"""POST /v1/compare — a handful of torques through several strategies."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body, Response

from .. import adapter, examples
from ..dependencies import SettingsDep, SolverDep
from ..routing import validated_json_route
from ..schemas.compare import CompareRequest, CompareResponse
from ._responses import POST_ERRORS, ok_examples

__all__ = ["router"]

router = APIRouter(prefix="/v1", tags=["allocation"], route_class=validated_json_route("compare"))


@router.post(
    "/compare",
    operation_id="compare_strategies",
    summary="Run torques through several strategies side by side",
    response_model=CompareResponse,
    responses={**POST_ERRORS, **ok_examples(examples.response_examples("compare"))},
)
async def compare(
    request: Annotated[CompareRequest, Body(openapi_examples=examples.COMPARE)],
    settings: SettingsDep,
    solve: SolverDep,
) -> Response:
    """Each strategy entry (default: all three) allocates every torque; `results[k].allocations[i]`
    is entry k on torque i, in the same form as POST /v1/allocate."""
    body = await solve(adapter.compare_json, request, settings.default_model)
    return Response(content=body, media_type="application/json")
