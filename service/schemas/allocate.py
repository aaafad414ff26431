"""POST /v1/allocate: one torque request, and the allocation it gets back.

The request is a union over ``strategy`` (default ``nonnegative_qp``), generated from the library's
strategy registry by :mod:`service.schemas.requests`, so ``options`` are validated against the chosen
strategy's own fields.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from allocator import STATUSES

from .common import TORQUE_FRAME, Eye, Gaze, OptionValue, RequestModel, ResponseModel, Torque, Vector3
from .eye_model import ModelChoice

__all__ = ["AllocateFields", "AllocationResponse", "TargetFields", "Status", "EchoedOptions"]


class TargetFields(RequestModel):
    """Which eye and geometry the request is for."""

    eye: Eye | None = Field(None, description="Eye; default the model's own (right). A left eye is the mirror image.")
    model: ModelChoice | None = None


class AllocateFields(TargetFields):
    """The fields of an allocate request besides ``strategy`` and ``options`` (see
    :mod:`service.schemas.requests`)."""

    torque: Torque
    gaze: Gaze | None = Field(None, description="Gaze at which G is computed; null or absent: primary position.")


ByMuscle = dict[str, float]
Status = Literal[STATUSES]  # type: ignore[valid-type]
BoundCode = Literal["free", "lower", "upper", "below_lower", "above_upper"]
#: The options a response echoes: the request's ``options`` object, defaults omitted.
EchoedOptions = dict[str, OptionValue]


class AllocationResponse(ResponseModel):
    """One allocation. Per-muscle quantities are objects keyed by muscle name."""

    muscles: list[str] = Field(description="The model's muscle names, in its order.")
    forces: ByMuscle = Field(
        description="Activation force Fᵢ per muscle, N (LR-equivalent: G is λ-scaled, so 1.471 N is 100 % activation)."
    )
    tensions: ByMuscle = Field(description="Tension λᵢFᵢ per muscle, N: the pull of the muscle on the globe.")
    torque: Vector3 = Field(description=f"Requested torque [x, y, z], {TORQUE_FRAME}.")
    produced_torque: Vector3 = Field(description=f"Torque G F the forces produce [x, y, z], {TORQUE_FRAME}.")
    residual_torque: Vector3 = Field(description=f"Requested − produced torque [x, y, z], {TORQUE_FRAME}.")
    residual_norm: float = Field(description="Euclidean norm of residual_torque, N·mm (frame-independent).")
    status: Status = Field(
        description="optimal; unattainable (no admissible forces produce T — see the residual); negative_tension "
        "(a pushing force, reported as computed); above_maximum; solver_error."
    )
    active: list[str] = Field(description="Muscles with F > tolerance.")
    negative: list[str] = Field(description="Muscles with F < −tolerance (only the pseudo-inverse produces them).")
    bound: dict[str, BoundCode] = Field(description="Per muscle: free, lower, upper, below_lower or above_upper.")
    null_space_forces: ByMuscle = Field(
        description="(I − G⁺G) F per muscle, N: the part of F that produces no torque."
    )
    internal_load: float = Field(description="Norm of null_space_forces, N (co-contraction carried in the null space).")
    co_contraction: float = Field(
        description="Σᵢ|Fᵢ|‖gᵢ‖ − ‖G F‖, N·mm (frame-independent): torque spent by muscles fighting each other."
    )
    co_contraction_index: float = Field(
        description="co_contraction / Σᵢ|Fᵢ|‖gᵢ‖, dimensionless, 0 (no antagonism) … 1."
    )
    objective: float = Field(description="Σᵢ wᵢFᵢ², N² (weights wᵢ in 1/N² make it dimensionless; default wᵢ = 1).")
    certificate: float | None = Field(
        description="Largest optimality-condition violation found, relative to 1 + ‖T‖ (dimensionless); "
        "null when the strategy is not certified."
    )
    backend: str = Field(description="Solver that produced this answer (e.g. active_set, osqp, numpy_pinv).")
    strategy: str = Field(description="Strategy used.")
    options: EchoedOptions = Field(description="Options as given in the request (defaults omitted).")
    model: str = Field(description="Eye model name.")
    eye: Eye = Field(description="Eye the model describes.")
    wrap: str = Field(description="Wrap sphere: virtual_globe (each muscle's own, SEE++) or globe.")
    gaze: Gaze | None = Field(description="The gaze used, normalised; null: primary position.")
    tolerance: float = Field(description="Tolerance used, N (see the strategy's tolerance option).")
    solve_time_s: float = Field(description="Time the strategy spent solving, s (excludes HTTP and validation).")
    switched_off: list[str] = Field(description="Muscles switched off by redistribution (pseudo_inverse).")
    minimal_sets: list[list[str]] | None = Field(
        None, description="Every minimal muscle set (min_activation with all_sets=true)."
    )
