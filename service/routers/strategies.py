"""GET /v1/strategies — strategies, their options, installed backends, the paper's groups."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from .. import adapter, examples
from ..schemas.strategies import StrategiesResponse
from ._responses import V1_ERRORS, ok_examples

__all__ = ["router"]

router = APIRouter(prefix="/v1", tags=["reference"])


@router.get(
    "/strategies",
    operation_id="list_strategies",
    summary="List strategies and their options",
    response_model=StrategiesResponse,
    responses={**V1_ERRORS, **ok_examples(examples.response_examples("strategies"))},
)
def list_strategies() -> Any:
    """Names, descriptions, and options (type, default, unit, meaning, choices) of every strategy;
    the nonnegative_qp backends installed here; the paper's Table 4 groups by muscle name."""
    return adapter.describe_strategies()
