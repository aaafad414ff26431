"""The one error body every non-2xx response uses."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .common import ResponseModel

__all__ = ["ErrorDetail", "ErrorResponse", "ErrorKind", "ERROR_KINDS"]

#: Every value of ``ErrorResponse.error`` (generated clients parse it as an enum, so a new kind is added
#: here; tests/service/test_spec_properties.py checks that every kind the service raises is listed).
ERROR_KINDS = (
    "validation_error", "invalid_input", "bad_request", "unauthorized", "not_found", "method_not_allowed",
    "body_too_large", "unsupported_media_type", "batch_too_large", "over_cost_budget", "over_memory_limit",
    "non_finite_result", "solve_timeout",
    "server_busy", "http_error", "internal_error",
)
ErrorKind = Literal[ERROR_KINDS]  # type: ignore[valid-type]


class ErrorDetail(ResponseModel):
    loc: list[str | int] = Field(description="Where the problem is: 'body' or 'query', then field names and indices.")
    field: str = Field(description="The same location written as a path, e.g. torque[0] or options.upper.SO.")
    msg: str = Field(description="What is wrong, as a sentence.")
    type: str = Field(description="Machine-readable kind of problem (e.g. finite_number, missing, option_error).")
    choices: list[str] | None = Field(None, description="The valid values, when the field takes one of a closed set.")


class ErrorResponse(ResponseModel):
    error: ErrorKind = Field(
        description="Kind of error: validation_error and invalid_input (422), unauthorized (401), not_found (404), "
        "method_not_allowed (405), body_too_large (413), unsupported_media_type (415), batch_too_large and "
        "over_cost_budget (422, a limit of this server), non_finite_result (422: the input led to a non-finite "
        "number in the result), solve_timeout (504), server_busy (503), internal_error "
        "(500), bad_request and http_error (other 4xx)."
    )
    message: str = Field(description="A sentence for a person; for validation errors the first problem.")
    detail: list[ErrorDetail] = Field(default_factory=list, description="Every problem found, for validation errors.")
    error_id: str | None = Field(None, description="Identifier of an internal error in the server log (500 only).")
