"""WebSocket /v1/stream: the messages of a session, as published in openapi/asyncapi.json.

The protocol is :mod:`service.routers.stream`'s (and docs/streaming.md's); these models describe it
for tools (``python -m service.asyncapi`` publishes them with the OpenAPI components they share:
gazes, the inline eye model, statuses, error details). The server validates a session's messages
as batch requests (the config merged with each block), not with these models; the AsyncAPI test
checks them against what a real server sends.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, Union

from pydantic import Field, StrictBool

from .allocate import EchoedOptions, Status
from .batch import Rows
from .common import TORQUE_FRAME, Eye, Gaze, GazeAngle, RequestModel, ResponseModel, Torque, Vector3
from .errors import ErrorKind
from .eye_model import ModelChoice

__all__ = ["CLIENT_MESSAGES", "SERVER_MESSAGES", "StreamConfig", "StreamSample", "StreamBlock", "StreamClose",
           "StreamConfigAck", "StreamSampleResult", "StreamBlockResult", "StreamError", "StreamErrorDetail"]

#: Any JSON value the client attaches to a message; the answer carries it back.
MessageId = Annotated[Any, Field(description="Any JSON value; echoed in the answer (null when absent).")]
CompactGaze = Annotated[list[GazeAngle], Field(min_length=2, max_length=2,
                                               description="[horizontal_deg, vertical_deg], degrees (Fick, Listing's "
                                               "law), each within ±50°.")]


class StreamConfig(RequestModel):
    """Set the session's strategy, options, model, eye and error policy (fields as in POST
    /v1/allocate/batch); later samples and blocks use them until the next config."""

    type: Literal["config"]
    strategy: str | None = Field(None, description="Strategy name (GET /v1/strategies); absent: nonnegative_qp.")
    options: EchoedOptions | None = Field(None, description="The strategy's options, checked as in a batch request.")
    model: ModelChoice | None = None
    eye: Eye | None = Field(None, description="Eye; default the model's own.")
    close_on_error: StrictBool | None = Field(None, description="Close the connection (code 1007) after an error "
                                              "answer instead of going on; default false.")
    id: MessageId = None


class StreamSample(RequestModel):
    """One torque (a tracker sample), at an optional gaze."""

    type: Literal["sample"] | None = Field(None, description="Optional: a message with `torque` is a sample.")
    torque: Torque
    gaze: Gaze | CompactGaze | None = Field(None, description="The gaze: an object as in POST /v1/allocate, or "
                                            "[horizontal_deg, vertical_deg]; absent: primary position.")
    id: MessageId = None


class StreamBlock(RequestModel):
    """Up to 1000 torques (STREAM_BLOCK_ROWS), with per-row or one gaze, as in POST /v1/allocate/batch."""

    type: Literal["block"] | None = Field(None, description="Optional: a message with `torques` is a block.")
    torques: list[Torque] = Field(min_length=1, max_length=1000,
                                  description=f"Requested torques [[x, y, z], …], {TORQUE_FRAME}; at most 1000 rows.")
    gazes_deg: list[CompactGaze] | None = Field(None, description="One [horizontal_deg, vertical_deg] per row, degrees.")
    gazes: list[Gaze | None] | None = Field(None, description="One gaze object per row (null: primary position).")
    gaze: Gaze | None = Field(None, description="One gaze for every row.")
    id: MessageId = None


class StreamClose(RequestModel):
    """Ask the server to close the connection (code 1000)."""

    type: Literal["close"]


class _Answer(ResponseModel):
    seq: int = Field(ge=0, description="Index of the client message this answers, counted from 0 (count).")


class StreamConfigAck(_Answer):
    """The session's configuration, as the server will use it."""

    type: Literal["config"]
    strategy: str = Field(description="Strategy used from now on.")
    model: str = Field(description="Eye model name.")
    eye: Eye = Field(description="Eye the model describes.")
    muscles: list[str] = Field(description="The model's muscle names: the column order of block tensions.")
    close_on_error: bool = Field(description="The error policy in force.")


class StreamSampleResult(_Answer):
    """The allocation of one sample."""

    type: Literal["sample"]
    id: MessageId
    tensions: dict[str, float] = Field(description="Tension λᵢFᵢ per muscle, N.")
    residual_torque: Vector3 = Field(description=f"Requested − produced torque [x, y, z], {TORQUE_FRAME}.")
    residual_norm: float = Field(description="Norm of residual_torque, N·mm.")
    status: Status = Field(description="Status of the allocation (see POST /v1/allocate).")


class StreamBlockResult(_Answer):
    """The allocations of a block, rows in the order sent."""

    type: Literal["block"]
    id: MessageId
    muscles: list[str] = Field(description="Muscle names: the column order of tensions.")
    tensions: Rows = Field(description="Tensions λᵢFᵢ, N, shape (rows, muscles).")
    residual_torque: Rows = Field(description=f"Requested − produced torques, shape (rows, 3), {TORQUE_FRAME}.")
    residual_norm: list[float] = Field(description="Norm of each residual, N·mm.")
    status: list[Status] = Field(description="Status of each row.")


class StreamErrorDetail(ResponseModel):
    """One problem of a stream message: ErrorDetail's fields; ``loc`` only for problems found by
    validation (a limit or a library error names the ``field`` alone)."""

    loc: list[str | int] | None = Field(None, description="Where the problem is: 'body', then field names and indices.")
    field: str = Field(description="The location as a path, e.g. torques[0] or options.upper.SO.")
    msg: str = Field(description="What is wrong, as a sentence.")
    type: str = Field(description="Machine-readable kind of problem.")
    choices: list[str] | None = Field(None, description="The valid values, when the field takes one of a closed set.")


class StreamError(_Answer):
    """A message the server could not answer: the error body of the HTTP routes, with ``seq`` and ``id``."""

    type: Literal["error"]
    id: MessageId
    error: ErrorKind = Field(description="Kind of error (as ErrorResponse.error).")
    message: str = Field(description="A sentence for a person.")
    detail: list[StreamErrorDetail] = Field(default_factory=list, description="Every problem found.")
    error_id: str | None = Field(None, description="Identifier of an internal error in the server log.")



#: What a client sends, and what the server answers, by message name.
CLIENT_MESSAGES: dict[str, type[RequestModel]] = {
    "config": StreamConfig, "sample": StreamSample, "block": StreamBlock, "close": StreamClose,
}
SERVER_MESSAGES: dict[str, type[ResponseModel]] = {
    "configAck": StreamConfigAck, "sampleResult": StreamSampleResult, "blockResult": StreamBlockResult,
    "error": StreamError,
}
ServerMessage = Union[StreamConfigAck, StreamSampleResult, StreamBlockResult, StreamError]
