"""POST /v1/hold — the tensions that hold a gaze (Listing's law) against passive loads."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body, Response
from pydantic import BaseModel

from allocator.dynamics.hold import hold as hold_gaze

from .. import adapter
from ..dependencies import SettingsDep, SolverDep
from ..routing import validated_json_route
from ..schemas.hold import HoldRequest, HoldResponse
from ._responses import POST_ERRORS, ok_examples

__all__ = ["router", "hold_one"]

router = APIRouter(prefix="/v1", tags=["allocation"], route_class=validated_json_route("hold"))

EXAMPLES: dict[str, dict[str, Any]] = {
    "adducted": {
        "summary": "Hold 20° adduction, 10° up (physiology and tissue on, nonnegative QP)",
        "value": {"gaze": {"horizontal_deg": 20.0, "vertical_deg": 10.0}},
    },
    "tissue_only_pseudo_inverse": {
        "summary": "Hold 15° abduction against tissue only, pseudo-inverse",
        "value": {"gaze": {"horizontal_deg": -15.0, "vertical_deg": 0.0}, "physiology": False,
                  "strategy": "pseudo_inverse"},
    },
}


def _response_examples() -> dict[str, dict[str, Any]]:
    from .hold_examples import RESPONSES

    return {k: {"summary": EXAMPLES[k]["summary"], "value": v} for k, v in RESPONSES.items()}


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


@router.post(
    "/hold",
    operation_id="hold",
    summary="Tensions that hold a gaze against passive tissue and muscle forces",
    response_model=HoldResponse,
    responses={**POST_ERRORS, **ok_examples(_response_examples())},
)
async def hold(
    request: Annotated[HoldRequest, Body(openapi_examples=EXAMPLES)],  # type: ignore[valid-type]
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
