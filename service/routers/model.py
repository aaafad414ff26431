"""GET /v1/model — the geometry in use and G at an optional gaze."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Query

from .. import adapter, examples
from ..dependencies import SettingsDep
from ..schemas.model import ModelQuery, ModelResponse
from ._responses import V1_ERRORS, ok_examples

__all__ = ["router"]

router = APIRouter(prefix="/v1", tags=["reference"])


@router.get(
    "/model",
    operation_id="get_model",
    summary="The eye model and its moment matrix G",
    response_model=ModelResponse,
    responses={**V1_ERRORS, **ok_examples(examples.response_examples("model"))},
)
def get_model(query: Annotated[ModelQuery, Query()], settings: SettingsDep) -> Any:
    """Points (mm, head frame), λ, maximum forces and sources of a bundled model, with G (mm, i.e.
    N·mm per N) and path lengths at the Fick gaze given by `horizontal_deg` / `vertical_deg`."""
    return adapter.describe_model(query, settings.default_model)
