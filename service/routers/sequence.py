"""POST /v1/allocate/sequence — a time series of torques with smoothing, rate limits and activation
dynamics through one ``allocator.allocate_sequence`` call (docs/temporal.md)."""

from typing import Annotated

from fastapi import APIRouter, Body, Response

from .. import adapter, examples
from ..dependencies import SettingsDep, SolverDep
from ..routing import validated_json_route
from ..schemas.requests import RequestSchemas
from ..schemas.sequence import SequenceResponse
from ._responses import POST_ERRORS, ok_examples

# No ``from __future__ import annotations``: see service/routers/allocate.py.

__all__ = ["build"]

def build(schemas: RequestSchemas) -> APIRouter:
    """The router, with the sequence request union of ``schemas``."""
    router = APIRouter(prefix="/v1", tags=["allocation"], route_class=validated_json_route("sequence"))

    @router.post(
        "/allocate/sequence",
        operation_id="allocate_sequence",
        summary="Allocate a time series of torques with smoothing and limits",
        response_model=SequenceResponse,
        responses={**POST_ERRORS, **ok_examples(examples.response_examples("sequence"))},
    )
    async def allocate_sequence(
        request: Annotated[schemas.sequence, Body(openapi_examples=examples.SEQUENCE)],  # type: ignore[name-defined]
        settings: SettingsDep,
        solve: SolverDep,
    ) -> Response:
        """Up to BATCH_LIMIT samples with their times (`times_s` or `dt_s`), one strategy
        (`nonnegative_qp`, or `min_activation` with hysteresis) and `temporal` options: `smoothing` ρ,
        `rate_limit_N_per_s`, `activation_ms`; `initial` forces; `horizon` causal or whole. The
        answer is the batch's arrays plus per step the limits that bound each muscle (`limits`),
        `switched` and `switches`. Priced and limited as a batch (BATCH_LIMIT, COST_BUDGET_S)."""
        body = await solve(adapter.allocate_sequence_json, request, settings.default_model)
        return Response(content=body, media_type="application/json")

    return router
