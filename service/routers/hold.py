"""POST /v1/hold — the tensions that hold a gaze (Listing's law) against passive loads."""

from typing import Annotated, Any

from fastapi import APIRouter, Body, Response
from pydantic import BaseModel

from allocator.dynamics.hold import hold as hold_gaze

from .. import adapter, examples
from ..dependencies import SettingsDep, SolverDep
from ..routing import validated_json_route
from ..schemas.hold import HoldResponse
from ..schemas.requests import RequestSchemas
from ._responses import POST_ERRORS, ok_examples

# No ``from __future__ import annotations``: see service/routers/allocate.py.

__all__ = ["build", "hold_one"]


def _switch(v: Any) -> Any:
    # Objects carry only what the client set, so the library applies its own defaults.
    return v.model_dump(exclude_unset=True) if isinstance(v, BaseModel) else v


def hold_one(req: Any, default_model: str) -> dict[str, Any]:
    """Validated request → :class:`~service.schemas.hold.HoldResponse` fields (library call, no maths)."""
    with adapter.inline_model_fields(req.model):
        r = hold_gaze(
            adapter._gaze(req.gaze),
            strategy=req.strategy,
            model=adapter.model_for(req.model, req.eye, default_model),
            physiology=_switch(req.physiology),
            tissue=_switch(req.tissue),
            **adapter._options(req.options),
        )
    d = r.to_dict()
    d.pop("rotation_matrix")
    d["allocation"] = adapter._allocation(r.allocation)
    d["allocation"]["options"] = adapter._options(req.options)
    return d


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
        body = adapter.dumps(adapter.checked(await solve(hold_one, request, settings.default_model), request))
        return Response(content=body, media_type="application/json")

    return router
