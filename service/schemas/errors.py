"""The one error body every non-2xx response uses."""

from __future__ import annotations

from pydantic import Field

from .common import ResponseModel

__all__ = ["ErrorDetail", "ErrorResponse"]


class ErrorDetail(ResponseModel):
    loc: list[str | int] = Field(description="Where the problem is: 'body' or 'query', then field names and indices.")
    field: str = Field(description="The same location written as a path, e.g. torque[0] or options.upper.SO.")
    msg: str = Field(description="What is wrong, as a sentence.")
    type: str = Field(description="Machine-readable kind of problem (e.g. finite_number, missing, option_error).")
    choices: list[str] | None = Field(None, description="The valid values, when the field takes one of a closed set.")


class ErrorResponse(ResponseModel):
    error: str = Field(
        description="Kind of error: validation_error, invalid_input, unauthorized, not_found, method_not_allowed, "
        "body_too_large, unsupported_media_type, batch_too_large, solve_timeout, server_busy, internal_error."
    )
    message: str = Field(description="A sentence for a person; for validation errors the first problem.")
    detail: list[ErrorDetail] = Field(default_factory=list, description="Every problem found, for validation errors.")
    error_id: str | None = Field(None, description="Identifier of an internal error in the server log (500 only).")
