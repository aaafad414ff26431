"""OpenAPI ``responses`` entries shared by the routers: the error body for each status, and examples."""

from __future__ import annotations

from typing import Any

from ..schemas.errors import ErrorResponse

__all__ = ["errors", "ok_examples", "V1_ERRORS", "POST_ERRORS"]

_DESCRIPTIONS = {
    401: "API_TOKEN is set and the bearer token is missing or wrong.",
    413: "The body is larger than BODY_LIMIT_BYTES.",
    415: "The body is declared with a Content-Type other than application/json.",
    422: "Invalid input: the field path and a sentence for each problem (NaN/Infinity, wrong lengths, "
         "out-of-range gaze or torque, unknown fields, options the strategy does not take, library errors).",
    500: "Internal error: the body carries an error id that the server log records with the traceback.",
    503: "Busy: earlier solves that exceeded SOLVE_TIMEOUT_S still run on this worker; retry later (Retry-After).",
    504: "The solve took longer than SOLVE_TIMEOUT_S.",
}


def errors(*codes: int) -> dict[int | str, dict[str, Any]]:
    return {c: {"model": ErrorResponse, "description": _DESCRIPTIONS[c]} for c in codes}


def ok_examples(examples: dict[str, dict[str, Any]]) -> dict[int | str, dict[str, Any]]:
    """A 200 entry with named examples, ``{name: {"summary": ..., "value": ...}}``."""
    return {200: {"content": {"application/json": {"examples": examples}}}}


V1_ERRORS = errors(401, 422, 500)
POST_ERRORS = errors(401, 413, 415, 422, 500, 503, 504)
