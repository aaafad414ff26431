"""Errors → JSON bodies (:class:`~service.schemas.errors.ErrorResponse`), one handler per kind.

* request validation (pydantic) → 422, every problem with its field path and a sentence;
* :class:`allocator.AllocatorError` (the library's typed input errors) → 422 with its message and choices;
* :class:`ServiceError` subclasses raised by the service → their own status (401, 415, 422, 503, 504);
* Starlette HTTP errors (404, 405, ...) → their status; a body that cannot be parsed at all → 422;
* anything else → 500 with an error id that is logged with the traceback; the body has no traceback.
"""

from __future__ import annotations

import logging
import re
import uuid
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from allocator import AllocatorError, UnknownStrategyError
from allocator.geometry import GAZE_LIMIT_REASON

from .schemas.common import DISCRIMINATOR_TAGS, GAZE_LIMIT_DEG, REQUEST_TORQUE_LIMIT_NMM

__all__ = [
    "ServiceError",
    "InputError",
    "BatchTooLarge",
    "OverMemoryLimit",
    "SolveTimeout",
    "ServerBusy",
    "Unauthorized",
    "UnsupportedMediaType",
    "MAX_DETAILS",
    "error_body",
    "install_error_handlers",
    "field_path",
]

log = logging.getLogger("service.errors")

#: Most problems listed in one error body's ``detail`` (the message counts them all): a 100 000-row
#: batch of NaNs would otherwise answer with tens of megabytes of identical sentences.
MAX_DETAILS = 20
#: Longest echo of a rejected input value in a message, characters.
MAX_ECHO = 60


class ServiceError(Exception):
    """An error the service reports with a fixed status and error kind."""

    status_code = 400
    error = "bad_request"
    headers: dict[str, str] | None = None

    def __init__(self, message: str):
        super().__init__(message)
        self.message = message


class InputError(ServiceError):
    """A request that is well-formed but not acceptable (422), naming the field."""

    status_code = 422
    error = "invalid_input"

    def __init__(self, field: str, reason: str, choices: list[str] | None = None, kind: str = "invalid_input"):
        super().__init__(f"{field}: {reason}")
        self.field, self.reason, self.choices, self.kind = field, reason, choices, kind


class BatchTooLarge(InputError):
    error = "batch_too_large"


class OverMemoryLimit(InputError):
    """A solve that needed more memory than SOLVER_MEMORY_LIMIT_BYTES (its estimate was too low): 422."""

    error = "over_memory_limit"


class SolveTimeout(ServiceError):
    status_code = 504
    error = "solve_timeout"


class ServerBusy(ServiceError):
    status_code = 503
    error = "server_busy"
    headers = {"Retry-After": "5"}


class Unauthorized(ServiceError):
    status_code = 401
    error = "unauthorized"
    headers = {"WWW-Authenticate": "Bearer"}


class UnsupportedMediaType(ServiceError):
    status_code = 415
    error = "unsupported_media_type"


def error_body(error: str, message: str, detail: list[dict[str, Any]] | None = None, error_id: str | None = None) -> dict:
    body: dict[str, Any] = {"error": error, "message": message, "detail": detail or []}
    if error_id is not None:
        body["error_id"] = error_id
    return body


# ------------------------------------------------------------------------------------ validation


def field_path(loc: tuple[Any, ...] | list[Any]) -> tuple[list[str | int], str]:
    """Pydantic location → (location without union-branch tags, ``a.b[0].c`` path without 'body'/'query')."""
    clean: list[str | int] = [p for p in loc if not (isinstance(p, str) and p in DISCRIMINATOR_TAGS)]
    # '[key]' marks an error in a mapping's key (the muscle name itself), not in its value.
    parts = [p for p in clean[1:] if p != "[key]"] if clean and clean[0] in ("body", "query", "path") else clean
    text = ""
    for p in parts:
        text += f"[{p}]" if isinstance(p, int) else (f".{p}" if text else str(p))
    return clean, text or (str(clean[0]) if clean else "body")


def _hint(path: str) -> str:
    root = re.split(r"[.\[]", path, maxsplit=1)[0]
    if root in ("torque", "torques"):
        return f" (N·mm; each torque component must lie within ±{REQUEST_TORQUE_LIMIT_NMM:g} N·mm)"
    if root in ("gaze", "gazes", "gazes_deg", "horizontal_deg", "vertical_deg"):
        return f" (degrees; {GAZE_LIMIT_REASON})"
    return ""


class _Echo:
    """An input value as its ``repr``, cut to :data:`MAX_ECHO` characters (a rejected value can be a
    megabyte-long nested list)."""

    def __init__(self, value: Any):
        self.value = value

    def __repr__(self) -> str:
        text = repr(self.value)
        return text if len(text) <= MAX_ECHO else text[: MAX_ECHO - 1] + "…"


def _sentence(err: dict[str, Any], path: str) -> str:
    t, ctx = err.get("type", ""), err.get("ctx") or {}
    got = _Echo(err.get("input"))
    if t == "missing":
        return "is required"
    if t == "extra_forbidden":
        return "is not a known field (check its spelling against the schema at /openapi.json)"
    if t == "finite_number":
        return "must be a finite number (NaN and Infinity are not accepted)"
    if t in ("float_type", "float_parsing", "int_type", "int_parsing", "int_from_float"):
        return f"must be a number, got {got!r}"
    if t in ("bool_type", "bool_parsing"):
        return f"must be true or false, got {got!r}"
    if t in ("greater_than_equal", "greater_than", "less_than_equal", "less_than"):
        op = {"greater_than_equal": "≥", "greater_than": ">", "less_than_equal": "≤", "less_than": "<"}[t]
        limit = ctx.get("ge", ctx.get("gt", ctx.get("le", ctx.get("lt"))))
        return f"must be {op} {limit:g}, got {got!r}{_hint(path)}"
    if t in ("too_short", "too_long"):
        n = ctx.get("min_length") if t == "too_short" else ctx.get("max_length")
        word = "at least" if t == "too_short" else "at most"
        tail = " (a torque is [x, y, z])" if _hint(path).startswith(" (N·mm") and n == 3 else ""
        return f"must have {word} {n} item{'s' if n != 1 else ''}, got {ctx.get('actual_length')}{tail}"
    if t == "list_type":
        return "must be an array"
    if t in ("dict_type", "model_type", "model_attributes_type"):
        return "must be a JSON object"
    if t == "string_type":
        return "must be a string"
    if t in ("literal_error", "enum"):
        return f"must be one of {ctx.get('expected')}, got {got!r}"
    if t == "string_pattern_mismatch":
        return f"must match the pattern {ctx.get('pattern')}"
    if t == "json_invalid":
        return f"the request body is not valid JSON ({ctx.get('error', 'parse error')})"
    msg = str(err.get("msg", "is invalid"))
    return msg[len("Value error, "):] if msg.startswith("Value error, ") else msg


def validation_details(errors: list[dict[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for err in errors[:MAX_DETAILS]:
        t = err.get("type", "")
        loc, path = field_path(err.get("loc", ()))
        if t == "json_invalid":
            # pydantic puts the character offset in the location; it belongs in the sentence.
            pos = loc[1] if len(loc) > 1 else "?"
            reason = (err.get("ctx") or {}).get("error", "parse error")
            msg = f"the request body is not valid JSON: {reason} at character {pos}"
            out.append({"loc": ["body"], "field": "body", "msg": msg, "type": t})
            continue
        if t == "missing" and path in ("body", "query"):
            out.append({"loc": loc, "field": path, "msg": "the request body is required (a JSON object)", "type": t})
            continue
        if t == "unknown_strategy" and isinstance(err.get("input"), dict):
            # The strategy union carries its own names (the app's registry) in the error context.
            loc, path = loc + ["strategy"], f"{path}.strategy" if path != "body" else "strategy"
            given = err["input"].get("strategy")
            reason = f"unknown strategy {_Echo(given)!r}" if "strategy" in err["input"] else "is required"
            exc = UnknownStrategyError(path, reason, (err.get("ctx") or {}).get("choices", "").split(", "))
            out.append(_library_detail(exc, loc, t))
            continue
        if t == "unknown_strategy":
            out.append({"loc": loc, "field": path, "msg": f"{path}: must be a JSON object", "type": "model_type"})
            continue
        out.append({"loc": loc, "field": path, "msg": f"{path}: {_sentence(err, path)}", "type": t})
    return out


# ------------------------------------------------------------------------------------ handlers


async def _on_validation(request: Request, exc: RequestValidationError) -> JSONResponse:
    errors = list(exc.errors())
    detail = validation_details(errors)
    message = detail[0]["msg"] if detail else "the request is invalid"
    if len(errors) > 1:
        more = len(errors) - 1
        message += f" (and {more} more problem{'s' if more > 1 else ''}"
        message += f"; detail lists the first {len(detail)})" if len(errors) > len(detail) else ")"
    return JSONResponse(error_body("validation_error", message, detail), status_code=422)


def _library_loc(field: str) -> list[str | int]:
    loc: list[str | int] = ["body"]
    for part in re.findall(r"[^.\[\]]+|\[\d+\]", field):
        loc.append(int(part[1:-1]) if part.startswith("[") else part)
    return loc


def _library_detail(exc: AllocatorError | InputError, loc: list[str | int] | None = None,
                    kind: str | None = None) -> dict[str, Any]:
    """One ``detail`` entry from an error's own attributes (field, message, choices): nothing is
    parsed back out of the message."""
    d: dict[str, Any] = {
        "loc": loc if loc is not None else _library_loc(exc.field),
        "field": exc.field,
        "msg": exc.message,
        "type": kind or (exc.kind if isinstance(exc, InputError) else type(exc).__name__),
    }
    if exc.choices is not None:
        d["choices"] = list(exc.choices)
    return d


async def _on_allocator_error(request: Request, exc: AllocatorError) -> JSONResponse:
    return JSONResponse(error_body("invalid_input", exc.message, [_library_detail(exc)]), status_code=422)


async def _on_service_error(request: Request, exc: ServiceError) -> JSONResponse:
    detail = [_library_detail(exc)] if isinstance(exc, InputError) else []
    return JSONResponse(error_body(exc.error, exc.message, detail), status_code=exc.status_code, headers=exc.headers)


_HTTP_KINDS = {404: "not_found", 405: "method_not_allowed", 413: "body_too_large", 415: "unsupported_media_type"}


#: FastAPI's detail when the body cannot be decoded at all (not UTF-8, ...): a 422 like any bad JSON.
_UNPARSEABLE = "There was an error parsing the body"


async def _on_http_error(request: Request, exc: StarletteHTTPException) -> JSONResponse:
    if exc.status_code == 400 and exc.detail == _UNPARSEABLE:
        if isinstance(exc.__cause__, RecursionError):
            # Python's JSON parser gives up near 1000 levels; no request of this API nests more than 5.
            msg = "the request body nests arrays and objects too deeply to parse (requests of this API nest at most 5 levels)"
        else:
            msg = "the request body could not be read as JSON (it must be UTF-8 encoded JSON text)"
        d = {"loc": ["body"], "field": "body", "msg": msg, "type": "json_invalid"}
        return JSONResponse(error_body("validation_error", msg, [d]), status_code=422)
    kind = _HTTP_KINDS.get(exc.status_code, "http_error")
    message = exc.detail if isinstance(exc.detail, str) else str(exc.detail)
    if exc.status_code == 404:
        message = f"no such endpoint: {request.method} {request.url.path} (see /docs for the list)"
    return JSONResponse(error_body(kind, message), status_code=exc.status_code, headers=getattr(exc, "headers", None))


async def _on_unhandled(request: Request, exc: Exception) -> JSONResponse:
    error_id = uuid.uuid4().hex
    log.error("error_id=%s %s %s failed", error_id, request.method, request.url.path, exc_info=exc)
    return JSONResponse(
        error_body("internal_error", f"internal error {error_id}; the server log has the details", error_id=error_id),
        status_code=500,
    )


def install_error_handlers(app: FastAPI) -> None:
    app.add_exception_handler(RequestValidationError, _on_validation)
    app.add_exception_handler(AllocatorError, _on_allocator_error)
    app.add_exception_handler(ServiceError, _on_service_error)
    app.add_exception_handler(StarletteHTTPException, _on_http_error)
    app.add_exception_handler(Exception, _on_unhandled)
