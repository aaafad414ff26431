"""WebSocket /v1/stream — continuous sample streams (an eye tracker at 1 kHz and more).

One connection carries a session: an optional ``config`` message (strategy, options, model, eye,
error policy), then any number of samples or blocks, each answered in order. Protocol (JSON text
messages; docs/streaming.md has a client):

* ``{"type": "config", "strategy": …, "options": {…}, "model": …, "eye": …, "close_on_error": false}``
  → ``{"type": "config", "seq": k, "strategy": …, "muscles": [...]}``. Fields as in POST
  /v1/allocate/batch; later samples use them until the next config.
* a sample ``{"torque": [x, y, z], "gaze": {…} | [h, v], "id": any}`` → ``{"type": "sample", "seq": k,
  "id": …, "tensions": {muscle: N}, "residual_torque": [x, y, z], "residual_norm": N·mm, "status": …}``
* a block ``{"torques": [[x, y, z], …], "gazes_deg": [[h, v], …] | "gazes": [...] | "gaze": {…}, "id": any}``
  → ``{"type": "block", "seq": k, "id": …, "muscles": [...], "tensions": [[N, …], …],
  "residual_torque": [[…], …], "residual_norm": [...], "status": [...]}`` (rows in the order sent,
  tension columns in the order of ``muscles``).
* ``{"type": "close"}`` → the server closes the connection (code 1000).
* temporal sessions: a config with ``"temporal": {"smoothing": ρ, "rate_limit_N_per_s": …,
  "activation_ms": …}`` (as POST /v1/allocate/sequence; strategy ``nonnegative_qp``) and optionally
  ``"dt_s"`` makes the connection a causal sequence: each sample carries ``"time_s"`` (or each block
  ``"times_s"``) unless the config gave ``dt_s``, every answer continues from the last forces of the
  previous one (the library's ``allocate_sequence`` with state, so the answers are those of one call
  over all samples), and carries ``"limits"`` ({muscle: rate | activation | upper | lower}) and
  ``"switched"``. ``{"type": "reset"}`` → ``{"type": "reset", "seq": k}`` forgets the state (the next
  sample starts from its own static answer). **A bad sample does not advance the state**: a message
  answered with an error (invalid fields, a time not after the last one, …) leaves the forces, the
  time and the warm start as they were, so the next good sample continues from the last good one.

Messages are text frames (binary frames are read as UTF-8 JSON too); answers are text frames.

Torques are N·mm in the head frame of the model ([x, y, z]: +x elevation, +y extorsion, +z adduction
for a right eye), gazes degrees (Fick angles, Listing's law), tensions N. ``seq`` counts the client's
messages from 0. A bad message is answered ``{"type": "error", "seq": k, "id": …, "error": …,
"message": …, "detail": [...]}`` and the stream goes on, unless the session's config set
``close_on_error`` (then the server closes with code 1007 after the error message).

Every block is validated as a batch request (the session config merged with the block), so the
rules, limits and messages are those of POST /v1/allocate/batch; a block may have at most
:data:`STREAM_BLOCK_ROWS` rows, and its estimate is held to COST_BUDGET_S and MEMORY_BUDGET_BYTES as
an HTTP request's. With
API_TOKEN set, the handshake must carry ``Authorization: Bearer <API_TOKEN>``; otherwise the server
refuses the handshake with a 401 and the usual error body. A handshake from a browser page (an
``Origin`` header) is accepted only from the server's own origin or one of CORS_ORIGINS (else 403
with the error body): a token-less local server must not be usable by any web site the user visits.

A block whose estimate is not cheap (:mod:`service.costs`) is solved in a killable solver process
with the HTTP routes' SOLVE_TIMEOUT_S, MAX_CONCURRENT_SOLVES and memory cap (a timeout or a busy
server is an error message, the stream goes on); cheap ones on the event loop. The handler yields to
the event loop after every message, so a client that pipelines thousands of messages shares the
loop with every other client.
"""

from __future__ import annotations

import asyncio
import logging
import math
import uuid
from typing import Any
from urllib.parse import urlsplit

import anyio.to_thread
from fastapi import APIRouter, WebSocket, WebSocketDisconnect
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import TypeAdapter

from allocator import AllocatorError

from .. import adapter
from ..costs import estimate
from ..dependencies import UNAUTHORIZED_MESSAGE, solver_for, token_accepted
from ..errors import InputError, ServiceError, error_body, validation_details
from ..routing import INLINE_BODY_BYTES, parse_json

__all__ = ["router", "fallback", "STREAM_BLOCK_ROWS", "origin_allowed"]

router = APIRouter(prefix="/v1", tags=["allocation"])
#: Answers a WebSocket handshake on any other path (included after every other route).
fallback = APIRouter()

#: Most rows in one block message (a second of a 1 kHz tracker).
STREAM_BLOCK_ROWS = 1000
#: Fields a config message may set (those of a batch request that are not per row).
CONFIG_FIELDS = ("strategy", "options", "model", "eye", "temporal", "dt_s")

log = logging.getLogger("service.errors")


class _Session:
    def __init__(self, default_model: str, batch_limit: int, batch: TypeAdapter, sequence: TypeAdapter,
                 budget_s: float, memory_budget_bytes: int | None = None) -> None:
        self.batch = batch  # the app's batch request schema (generated from the strategy registry)
        self.sequence = sequence  # the app's sequence request schema (temporal sessions)
        self.config: dict[str, Any] = {}
        self.close_on_error = False
        self.default_model = default_model
        self.batch_limit = batch_limit
        self.budget_s = budget_s
        self.memory_budget_bytes = memory_budget_bytes
        self.state: Any = None  # the causal sequence of a temporal session

    def configure(self, msg: dict[str, Any]) -> dict[str, Any]:
        unknown = sorted(set(msg) - set(CONFIG_FIELDS) - {"type", "close_on_error", "id"})
        if unknown:
            raise InputError(unknown[0], f"is not a config field (config fields: {', '.join(CONFIG_FIELDS)}, "
                                         "close_on_error)")
        policy = msg.get("close_on_error", self.close_on_error)
        if not isinstance(policy, bool):
            raise InputError("close_on_error", "must be true or false")
        config = {k: msg[k] for k in CONFIG_FIELDS if k in msg}
        # An inline model is read once here, not re-sent with every sample; its cost is the blocks'.
        temporal = "temporal" in config or "dt_s" in config
        # Validated now (with a stand-in torque), so a bad config is reported here, not on every sample.
        req = self._validate({**config, "torques": [[0.0, 0.0, 0.0]]}, temporal)
        model = adapter.model_for(req.model, req.eye, self.default_model)
        state = adapter.start_stream_sequence(req, req.temporal, model) if temporal else None
        self.config, self.close_on_error, self.state = config, policy, state
        out = {"strategy": req.strategy, "model": model.name, "eye": model.eye, "muscles": list(model.muscles),
               "close_on_error": policy}
        if temporal:
            out["temporal"] = state.settings.to_dict(model.muscles)
        return out

    def reset(self) -> None:
        if self.state is not None:
            self.state.reset()

    def _validate(self, data: dict[str, Any], temporal: bool = False) -> Any:
        try:
            return (self.sequence if temporal else self.batch).validate_python(data)
        except Exception as exc:
            errors = getattr(exc, "errors", None)
            if errors is None:
                raise
            raise RequestValidationError(
                [{**e, "loc": ("body", *e.get("loc", ()))} for e in exc.errors(include_url=False)]
            ) from None

    def block(self, msg: dict[str, Any]) -> tuple[Any, Any]:
        """A sample or block message → (validated batch request, cost); raises a 4xx-kind error."""
        if "torque" in msg:
            allowed = {"torque", "gaze", "id", "type"} | ({"time_s"} if self.state is not None else set())
            extra = sorted(set(msg) - allowed)
            if extra:
                raise InputError(extra[0], "is not a sample field (a sample is {torque, gaze, id}"
                                 + (", time_s in a temporal session)" if self.state is not None else ")"))
            data: dict[str, Any] = {**self.config, "torques": [msg["torque"]]}
            if "time_s" in msg:
                data["times_s"] = [msg["time_s"]]
            gaze = msg.get("gaze")
            if isinstance(gaze, list):
                data["gazes_deg"] = [gaze]
            elif gaze is not None:
                data["gaze"] = gaze
        elif "torques" in msg:
            data = {**self.config, **{k: v for k, v in msg.items() if k not in ("id", "type")}}
            rows = len(msg["torques"]) if isinstance(msg["torques"], list) else 0
            if rows > STREAM_BLOCK_ROWS:
                raise InputError("torques", f"has {rows} rows; a stream block may have at most {STREAM_BLOCK_ROWS} "
                                            "(send smaller blocks, or POST /v1/allocate/batch)")
        else:
            raise InputError("body", "a message is a sample {torque, gaze}, a block {torques, gazes_deg}, "
                                     "{type: config, …} or {type: close}")
        temporal = self.state is not None
        cost = estimate("sequence" if temporal else "batch", data, batch_limit=self.batch_limit,
                        budget_s=self.budget_s, memory_budget_bytes=self.memory_budget_bytes,
                        limit_name="COST_BUDGET_S per stream block", memory_limit_name="MEMORY_BUDGET_BYTES per stream block")
        return self._validate(data, temporal), cost


def _batch_adapter(app: Any) -> TypeAdapter:
    """A validator for the app's batch request schema, built once per app."""
    ta = getattr(app.state, "stream_batch_adapter", None)
    if ta is None:
        ta = app.state.stream_batch_adapter = TypeAdapter(app.state.request_schemas.batch)
    return ta


def _sequence_adapter(app: Any) -> TypeAdapter:
    """A validator for the app's sequence request schema (temporal sessions), built once per app."""
    ta = getattr(app.state, "stream_sequence_adapter", None)
    if ta is None:
        ta = app.state.stream_sequence_adapter = TypeAdapter(app.state.request_schemas.sequence)
    return ta


def _error(exc: Exception) -> dict[str, Any]:
    """A stream error message's body, as the HTTP routes would answer the same problem."""
    if isinstance(exc, RequestValidationError):
        errors = list(exc.errors())
        detail = validation_details(errors)
        message = detail[0]["msg"] if detail else "the message is invalid"
        if len(errors) > 1:
            message += f" (and {len(errors) - 1} more)"
        return error_body("validation_error", message, detail)
    if isinstance(exc, AllocatorError):
        d = {"field": exc.field, "msg": exc.message, "type": type(exc).__name__}
        if exc.choices is not None:
            d["choices"] = list(exc.choices)
        return error_body("invalid_input", exc.message, [d])
    if isinstance(exc, InputError):
        return error_body(exc.error, exc.message, [{"field": exc.field, "msg": exc.message, "type": exc.kind}])
    assert isinstance(exc, ServiceError)
    return error_body(exc.error, exc.message)


def origin_allowed(origin: str | None, host: str | None, allowed: list[str]) -> bool:
    """Whether a handshake's ``Origin`` may use the stream: none (not a browser), the server's own
    (same host and port as the ``Host`` header), or one of CORS_ORIGINS."""
    if origin is None:
        return True
    if origin in allowed or "*" in allowed:
        return True
    try:
        netloc = urlsplit(origin).netloc
    except ValueError:
        return False
    return bool(netloc) and host is not None and netloc.lower() == host.strip().lower()


async def _deny(websocket: WebSocket, status: int, error: str, message: str,
                headers: dict[str, str] | None = None) -> None:
    """Refuse a handshake: the status and the usual error body where the server can send one (the
    ASGI denial-response extension; uvicorn has it), else a close before accepting (HTTP 403)."""
    if "websocket.http.response" in websocket.scope.get("extensions", {}):
        await websocket.send_denial_response(JSONResponse(error_body(error, message), status_code=status,
                                                          headers=headers))
    else:
        await websocket.close(code=1008, reason=f"{error}: {message}"[:120])


def _message_id(msg: dict[str, Any]) -> Any:
    """The message's ``id``, echoed in its answer: any JSON value but a non-finite number (JSON has none)."""
    mid = msg.get("id")
    if isinstance(mid, float) and not math.isfinite(mid):
        raise InputError("id", "must be a finite number, a string or any other JSON value (NaN and numbers out of "
                               "the float range cannot be echoed)")
    return mid


@fallback.websocket("/{path:path}", name="unknown_websocket")
async def unknown_websocket(websocket: WebSocket, path: str) -> None:
    """Any WebSocket path but /v1/stream: 403 with the error body, naming the one there is."""
    await _deny(websocket, 403, "not_found", f"there is no WebSocket endpoint at /{path[:80]}; the stream is /v1/stream")


@router.websocket("/stream", name="stream")
async def stream(websocket: WebSocket) -> None:
    """The session loop: one answer per message, in order (see the module docstring)."""
    settings = websocket.app.state.settings
    if not origin_allowed(websocket.headers.get("origin"), websocket.headers.get("host"), settings.cors_origins):
        await _deny(websocket, 403, "forbidden_origin",
                    f"a browser page from {websocket.headers.get('origin', '')[:80]!r} may not use this stream; allowed: "
                    "the server's own origin and CORS_ORIGINS")
        return
    if not token_accepted(settings, websocket.headers.get("authorization")):
        await _deny(websocket, 401, "unauthorized", UNAUTHORIZED_MESSAGE, {"WWW-Authenticate": "Bearer"})
        return
    await websocket.accept()
    session = _Session(settings.default_model, settings.batch_limit, _batch_adapter(websocket.app),
                       _sequence_adapter(websocket.app), settings.cost_budget_s, settings.memory_budget_bytes)
    seq = -1
    try:
        while True:
            # Queued frames are received (and small answers sent) without suspending: yield every
            # message, so that a pipelining client shares the loop with every other one.
            await asyncio.sleep(0)
            message = await websocket.receive()
            if message["type"] == "websocket.disconnect":
                return
            seq += 1
            mid = None
            try:
                # Text frames are JSON; a binary frame is read as UTF-8 JSON too.
                raw = message.get("bytes") or (message.get("text") or "").encode()
                if len(raw) > INLINE_BODY_BYTES:
                    msg = await anyio.to_thread.run_sync(parse_json, raw)
                else:
                    msg = parse_json(raw)
                if not isinstance(msg, dict):
                    raise InputError("body", "a message must be a JSON object")
                mid = _message_id(msg)
                kind = msg.get("type")
                if kind == "close":
                    await websocket.close(code=1000)
                    return
                if kind == "config":
                    out = {"type": "config", "seq": seq, "id": mid, **session.configure(msg)}
                elif kind == "reset":
                    session.reset()
                    out = {"type": "reset", "seq": seq, "id": mid}
                elif kind not in (None, "sample", "block"):
                    raise InputError("type", f"unknown message type {str(kind)[:40]!r} (valid choices: config, "
                                             "sample, block, reset, close)",
                                     ["config", "sample", "block", "reset", "close"])
                else:
                    req, cost = session.block(msg)
                    # Cheap blocks on the loop; the rest in a solver process, with the HTTP timeout and cap.
                    solver = solver_for(websocket, cost)
                    if session.state is None:
                        result = await solver(adapter.allocate_block, req, settings.default_model)
                    else:  # the state travels with the block and comes back advanced (kept only on success)
                        result, session.state = await solver(adapter.stream_sequence_block, req, session.state)
                    if "torque" in msg:
                        names = result["muscles"]
                        out = {"type": "sample", "seq": seq, "id": mid,
                               "tensions": dict(zip(names, result["tensions"][0].tolist())),
                               "residual_torque": result["residual_torque"][0],
                               "residual_norm": result["residual_norm"][0], "status": result["status"][0]}
                        if "limits" in result:
                            out["limits"] = result["limits"][0]
                            out["switched"] = result["switched"][0]
                    else:
                        out = {"type": "block", "seq": seq, "id": mid, **result}
            except (RequestValidationError, AllocatorError, ServiceError, Exception) as exc:
                if isinstance(exc, (RequestValidationError, AllocatorError, ServiceError)):
                    body = _error(exc)
                else:  # a bug, not the client's: logged with an id, the stream goes on
                    error_id = uuid.uuid4().hex
                    log.error("error_id=%s /v1/stream message %d failed", error_id, seq, exc_info=exc)
                    body = error_body("internal_error", f"internal error {error_id}; the server log has the details",
                                      error_id=error_id)
                await websocket.send_text(adapter.dumps({"type": "error", "seq": seq, "id": mid, **body}).decode())
                if session.close_on_error:
                    await websocket.close(code=1007, reason="closed after an invalid message (close_on_error)")
                    return
                continue
            await websocket.send_text(adapter.dumps(out).decode())
    except WebSocketDisconnect:
        return
