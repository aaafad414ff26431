"""POST /v1/allocate — one gaze torque request."""

from typing import Annotated, Any

from fastapi import APIRouter, Body, Response

from .. import adapter, examples
from ..dependencies import SettingsDep, SolverDep
from ..routing import validated_json_route
from ..schemas.allocate import AllocationResponse
from ..schemas.requests import RequestSchemas
from ._responses import POST_ERRORS, ok_examples

# No ``from __future__ import annotations`` here: the request type is the app's (a local of build),
# and FastAPI must see it as an object, not a string to resolve in the module's globals.

__all__ = ["build"]


def build(schemas: RequestSchemas) -> APIRouter:
    """The router, with the request union of ``schemas`` (built from the strategy registry)."""
    router = APIRouter(prefix="/v1", tags=["allocation"], route_class=validated_json_route("allocate"))

    @router.post(
        "/allocate",
        operation_id="allocate",
        summary="Allocate one torque to the muscles",
        response_model=AllocationResponse,
        responses={**POST_ERRORS, **ok_examples(examples.response_examples("allocate"))},
    )
    async def allocate(
        request: Annotated[schemas.allocate, Body(openapi_examples=examples.ALLOCATE)],  # type: ignore[name-defined]
        settings: SettingsDep,
        solve: SolverDep,
    ) -> Response:
        """Tensions and forces per muscle for one torque (N·mm, head frame) at an optional gaze.
        `strategy` selects the formulation (default `nonnegative_qp`) and `options` are checked against
        it. A torque the muscles cannot produce is a 200 with status `unattainable` and its residual.
        """
        # Solved on the event loop when the estimate is a few milliseconds or less (the bundled models with
        # the QP or the pseudo-inverse), in a killable solver process otherwise (service.dependencies.Solver).
        body = adapter.dumps(adapter.checked(await solve(adapter.allocate_one, request, settings.default_model), request))
        return Response(content=body, media_type="application/json")

    return router
