"""POST /v1/recording — a small tracker recording → per-sample torques and muscle tensions."""

from typing import Annotated, Any

from fastapi import APIRouter, Body, Response

from .. import adapter, examples
from ..dependencies import SettingsDep, SolverDep
from ..routing import validated_json_route
from ..schemas.recording import RecordingResponse
from ..schemas.requests import RequestSchemas
from ._responses import POST_ERRORS, ok_examples

# No ``from __future__ import annotations``: see service/routers/allocate.py.

__all__ = ["build"]


def build(schemas: RequestSchemas) -> APIRouter:
    """The router, with the request union of ``schemas`` (built from the strategy registry)."""
    router = APIRouter(prefix="/v1", tags=["allocation"], route_class=validated_json_route("recording"))

    @router.post(
        "/recording",
        operation_id="recording",
        summary="Muscle force histories from a small eye-tracker recording",
        response_model=RecordingResponse,
        responses={**POST_ERRORS, **ok_examples(examples.response_examples("recording"))},
    )
    async def recording(
        request: Annotated[schemas.recording, Body(openapi_examples=examples.RECORDING)],  # type: ignore[name-defined]
        settings: SettingsDep,
        solve: SolverDep,
    ) -> Response:
        """Samples in degrees (tracker convention: rightward, upward; null = missing) of one `eye` → valid
        segments (gaps and blinks never interpolated across), ω and α by a zero-phase filter and Listing's
        law, the torque components (inertia, tissue, passive muscle; N·mm, head frame, head assumed fixed)
        and each muscle's tension (N) per sample, with status and residual. Same processing and defaults
        as `eye-alloc recording` (docs/recording.md); at most 20 000 samples and the cost budget.
        """
        body = adapter.dumps(await solve(adapter.recording_one, request, settings.default_model))
        return Response(content=body, media_type="application/json")

    return router
