"""POST /v1/hold — the tensions that hold a gaze (Listing's law) against passive loads."""

from typing import Annotated

from fastapi import APIRouter, Body, Response
from .. import adapter, examples
from ..dependencies import SettingsDep, SolverDep
from ..routing import validated_json_route
from ..schemas.hold import HoldResponse
from ..schemas.requests import RequestSchemas
from ._responses import POST_ERRORS, ok_examples

# No ``from __future__ import annotations``: see service/routers/allocate.py.

__all__ = ["build"]


def build(schemas: RequestSchemas) -> APIRouter:
    """The router, with the request union of ``schemas`` (built from the strategy registry)."""
    router = APIRouter(prefix="/v1", tags=["allocation"], route_class=validated_json_route("hold"))

    @router.post(
        "/hold",
        operation_id="hold",
        summary="Tensions that hold a gaze against passive tissue and muscle forces",
        response_model=HoldResponse,
        responses={**POST_ERRORS, **ok_examples(examples.response_examples("hold"))},
    )
    async def hold(
        request: Annotated[schemas.hold, Body(openapi_examples=examples.HOLD)],  # type: ignore[name-defined]
        settings: SettingsDep,
        solve: SolverDep,
    ) -> Response:
        """Net hold torque kφ at a gaze (Fick angles with Listing's-law torsion, or an explicit rotation) and
        its allocation, N·mm and N in the head frame.
        `physiology` (default on: Thelen 2003 force–length curves) scales upper bounds by the active curve and
        subtracts the passive tensions' torque; `tissue` (default on: UPAT stiffness 2.225 N·mm/rad) sets k.
        A gaze the muscles cannot hold is a 200 with status `unattainable` and its residual.
        """
        body = adapter.dumps(adapter.checked(await solve(adapter.hold_one, request, settings.default_model), request))
        return Response(content=body, media_type="application/json")

    return router
