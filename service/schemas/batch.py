"""POST /v1/allocate/batch: N torques with one strategy, compact arrays back.

The row limit is the server's BATCH_LIMIT (default 100 000), checked by the route so that the
published schema does not depend on the configuration.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import Field, ValidationInfo, field_validator
from pydantic_core import PydanticCustomError

from .allocate import EchoedOptions, Status, TargetFields
from .common import TORQUE_FRAME, Eye, Gaze, GazeAngle, ResponseModel, Torque

__all__ = ["BatchFields", "BatchResponse"]


class BatchFields(TargetFields):
    """The fields of a batch request besides ``strategy`` and ``options`` (see :mod:`service.schemas.requests`)."""

    torques: list[Torque] = Field(
        min_length=1,
        description=f"Requested torques [[x, y, z], …], {TORQUE_FRAME}; at most BATCH_LIMIT rows "
        "(default 100 000).",
    )
    gaze: Gaze | None = Field(None, description="One gaze for every row (exclusive with gazes); absent: primary position.")
    gazes: list[Gaze | None] | None = Field(
        None, description="One gaze per row (same length as torques), any form; null entries are primary position."
    )
    gazes_deg: list[Annotated[list[GazeAngle], Field(min_length=2, max_length=2)]] | None = Field(
        None,
        description="One Fick gaze per row as [horizontal_deg, vertical_deg], degrees (+ adduction, + elevation; "
        "Listing's law), each within ±50°; same length as torques. The compact form: for large batches it is "
        "several times cheaper to send and to validate than gazes.",
        examples=[[[0.0, 0.0], [15.0, -5.0]]],
    )

    @field_validator("gazes", "gazes_deg")
    @classmethod
    def _one_per_row(cls, v: list[Any] | None, info: ValidationInfo) -> list[Any] | None:
        if v is None:
            return v
        given = [k for k in ("gaze", "gazes") if k != info.field_name and info.data.get(k) is not None]
        if given:
            raise PydanticCustomError(
                "gaze_conflict", "give only one of gaze (one for all rows), gazes or gazes_deg (one per row); "
                "got {fields}", {"fields": ", ".join(given + [info.field_name])},
            )
        n = len(info.data.get("torques") or ())
        if n and len(v) != n:
            raise PydanticCustomError(
                "gaze_count", "has {got} entries for {n} torques; give one gaze per torque", {"got": len(v), "n": n}
            )
        return v


Rows = list[list[float]]


class BatchResponse(ResponseModel):
    """N results as arrays; the muscle axis of every per-muscle array follows ``muscles``."""

    n: int = Field(description="Number of rows (torques), dimensionless count.")
    muscles: list[str] = Field(description="Muscle names: the column order of forces and tensions.")
    strategy: str = Field(description="Strategy used.")
    options: EchoedOptions = Field(description="Options as given in the request (defaults omitted).")
    model: str = Field(description="Eye model name.")
    eye: Eye = Field(description="Eye the model describes.")
    wrap: str = Field(description="Wrap sphere of the model.")
    forces: Rows = Field(description="Activation forces F, N (LR-equivalent), shape (N, muscles).")
    tensions: Rows = Field(description="Tensions λᵢFᵢ, N, shape (N, muscles): the pulls on the globe.")
    produced_torque: Rows = Field(description=f"Produced torques G F, shape (N, 3), {TORQUE_FRAME}.")
    residual_torque: Rows = Field(description=f"Requested − produced torques, shape (N, 3), {TORQUE_FRAME}.")
    residual_norm: list[float] = Field(description="Norm of each residual, N·mm, shape (N,).")
    status: list[Status] = Field(description="Status of each row (see POST /v1/allocate).")
    status_counts: dict[str, int] = Field(description="Number of rows per status (dimensionless counts).")
    active_count: list[int] = Field(description="Number of muscles with F > tolerance per row (count).")
    internal_load: list[float] = Field(description="Norm of the null-space part of F per row, N.")
    co_contraction: list[float] = Field(description="Σᵢ|Fᵢ|‖gᵢ‖ − ‖G F‖ per row, N·mm.")
    objective: list[float] = Field(description="Σᵢ wᵢFᵢ² per row, N².")
    backend: list[str] = Field(description="Solver that answered each row.")
    n_reference: int = Field(description="Rows the fast engine handed to the reference solver (count).")
    solve_time_s: float = Field(description="Time the strategy spent on the whole batch, s.")
