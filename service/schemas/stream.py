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

from allocator.temporal import LIMITS

from .allocate import EchoedOptions, Status
from .batch import Rows
from .common import TORQUE_FRAME, Eye, Gaze, GazeAngle, RequestModel, ResponseModel, Torque, Vector3, finite
from .errors import ErrorKind
from .eye_model import ModelChoice
from .sequence import TemporalConfig, TemporalUsed

__all__ = ["CLIENT_MESSAGES", "SERVER_MESSAGES", "StreamConfig", "StreamSample", "StreamBlock", "StreamReset",
           "StreamClose", "StreamConfigAck", "StreamSampleResult", "StreamBlockResult", "StreamResetAck", "StreamError",
           "StreamErrorDetail"]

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
    temporal: TemporalConfig | None = Field(None, description="Makes the session a causal sequence (as POST "
                                            "/v1/allocate/sequence; strategy nonnegative_qp): "
                                            "each answer continues from the last forces of the previous one, and "
                                            "carries limits and switched. Samples then need time_s (blocks times_s) "
                                            "unless dt_s is given.")
    dt_s: Annotated[float, Field(gt=0)] | None = Field(None, description="Constant sample interval of a temporal "
                                                       "session, s (a config with it alone is temporal too).")
    id: MessageId = None


class StreamSample(RequestModel):
    """One torque (a tracker sample), at an optional gaze."""

    type: Literal["sample"] | None = Field(None, description="Optional: a message with `torque` is a sample.")
    torque: Torque
    gaze: Gaze | CompactGaze | None = Field(None, description="The gaze: an object as in POST /v1/allocate, or "
                                            "[horizontal_deg, vertical_deg]; absent: primary position.")
    time_s: finite() | None = Field(None, description="Time of the sample, s, after the previous one (temporal "
                                    "sessions without dt_s only).")
    id: MessageId = None


class StreamBlock(RequestModel):
    """Up to 1000 torques (STREAM_BLOCK_ROWS), with per-row or one gaze, as in POST /v1/allocate/batch."""

    type: Literal["block"] | None = Field(None, description="Optional: a message with `torques` is a block.")
    torques: list[Torque] = Field(min_length=1, max_length=1000,
                                  description=f"Requested torques [[x, y, z], …], {TORQUE_FRAME}; at most 1000 rows.")
    gazes_deg: list[CompactGaze] | None = Field(None, description="One [horizontal_deg, vertical_deg] per row, degrees.")
    gazes: list[Gaze | None] | None = Field(None, description="One gaze object per row (null: primary position).")
    gaze: Gaze | None = Field(None, description="One gaze for every row.")
    times_s: list[finite()] | None = Field(None, description="Time of each row, s, increasing and after the previous "
                                           "message's (temporal sessions without dt_s only).")
    id: MessageId = None


class StreamReset(RequestModel):
    """Forget a temporal session's state: the next sample starts from its own static answer (a
    session without temporal options has no state; the answer is the same)."""

    type: Literal["reset"]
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
    id: MessageId
    muscles: list[str] = Field(description="The model's muscle names: the column order of block tensions.")
    close_on_error: bool = Field(description="The error policy in force.")
    temporal: TemporalUsed | None = Field(None, description="A temporal session's options as resolved (rates per "
                                          "muscle, N/s); absent otherwise.")


#: Per muscle, the limit that bounds it at a step (muscles no limit bounds are absent).
StepLimits = Annotated[dict[str, Literal[LIMITS]], Field(  # type: ignore[valid-type]
    description="{muscle: rate | activation | upper | lower} for the muscles a limit bounds at the step.")]


class StreamSampleResult(_Answer):
    """The allocation of one sample."""

    type: Literal["sample"]
    id: MessageId
    tensions: dict[str, float] = Field(description="Tension λᵢFᵢ per muscle, N.")
    residual_torque: Vector3 = Field(description=f"Requested − produced torque [x, y, z], {TORQUE_FRAME}.")
    residual_norm: float = Field(description="Norm of residual_torque, N·mm.")
    status: Status = Field(description="Status of the allocation (see POST /v1/allocate).")
    limits: StepLimits | None = Field(None, description="Temporal sessions only: the limits that bound each muscle.")
    switched: bool | None = Field(None, description="Temporal sessions only: whether the active set differs from the "
                                  "previous step's.")


class StreamBlockResult(_Answer):
    """The allocations of a block, rows in the order sent."""

    type: Literal["block"]
    id: MessageId
    muscles: list[str] = Field(description="Muscle names: the column order of tensions.")
    tensions: Rows = Field(description="Tensions λᵢFᵢ, N, shape (rows, muscles).")
    residual_torque: Rows = Field(description=f"Requested − produced torques, shape (rows, 3), {TORQUE_FRAME}.")
    residual_norm: list[float] = Field(description="Norm of each residual, N·mm.")
    status: list[Status] = Field(description="Status of each row.")
    limits: list[StepLimits] | None = Field(None, description="Temporal sessions only: per row, the limits that "
                                            "bound each muscle.")
    switched: list[bool] | None = Field(None, description="Temporal sessions only: per row, whether the active set "
                                        "differs from the previous step's.")


class StreamResetAck(_Answer):
    """The temporal state is forgotten."""

    type: Literal["reset"]
    id: MessageId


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
    "config": StreamConfig, "sample": StreamSample, "block": StreamBlock, "reset": StreamReset, "close": StreamClose,
}
SERVER_MESSAGES: dict[str, type[ResponseModel]] = {
    "configAck": StreamConfigAck, "sampleResult": StreamSampleResult, "blockResult": StreamBlockResult,
    "resetAck": StreamResetAck, "error": StreamError,
}
ServerMessage = Union[StreamConfigAck, StreamSampleResult, StreamBlockResult, StreamResetAck, StreamError]
