"""POST /v1/allocate — one gaze torque request."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body

from .. import adapter, examples
from ..dependencies import SettingsDep, SolverDep
from ..routing import ThreadedJSONRoute
from ..schemas.allocate import AllocateRequest, AllocationResponse
from ._responses import POST_ERRORS, ok_examples

__all__ = ["router"]

router = APIRouter(prefix="/v1", tags=["allocation"], route_class=ThreadedJSONRoute)


@router.post(
    "/allocate",
    operation_id="allocate",
    summary="Allocate one torque to the muscles",
    response_model=AllocationResponse,
    responses={**POST_ERRORS, **ok_examples(examples.response_examples("allocate"))},
)
async def allocate(
    request: Annotated[AllocateRequest, Body(openapi_examples=examples.ALLOCATE)],  # type: ignore[valid-type]
    settings: SettingsDep,
    solve: SolverDep,
) -> Any:
    """Tensions and forces per muscle for one torque (N·mm, head frame) at an optional gaze.

    `strategy` selects the formulation (default `nonnegative_qp`) and `options` are checked against
    it. A torque the muscles cannot produce is a 200 with status `unattainable` and its residual.
    """
    return await solve(adapter.allocate_one, request, settings.default_model)
