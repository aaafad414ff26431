"""POST /v1/allocate: one torque request, and the allocation it gets back.

The request is a union over ``strategy`` (default ``nonnegative_qp``), so ``options`` are validated
against the chosen strategy's own fields.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from allocator import STATUSES

from .common import (
    TORQUE_FRAME,
    Eye,
    Gaze,
    RequestModel,
    ResponseModel,
    Torque,
    Vector3,
    tagged_union,
)
from .eye_model import ModelChoice
from .options import MinActivationOptions, NonnegativeQPOptions, PseudoInverseOptions

__all__ = [
    "AllocateRequest",
    "AllocationResponse",
    "PseudoInverseAllocate",
    "NonnegativeQPAllocate",
    "MinActivationAllocate",
    "strategy_union",
    "TargetFields",
]

DEFAULT_STRATEGY = "nonnegative_qp"
STRATEGY_MESSAGE = "strategy must be one of 'pseudo_inverse', 'nonnegative_qp', 'min_activation'"


class TargetFields(RequestModel):
    """Which eye and geometry the request is for."""

    eye: Eye | None = Field(None, description="Eye; default the model's own (right). A left eye is the mirror image.")
    model: ModelChoice | None = None


class _AllocateBase(TargetFields):
    torque: Torque
    gaze: Gaze | None = Field(None, description="Gaze at which G is computed; null or absent: primary position.")


class PseudoInverseAllocate(_AllocateBase):
    """Allocate with the pseudo-inverse and the paper's constraint augmentation."""

    strategy: Literal["pseudo_inverse"]
    options: PseudoInverseOptions = Field(default_factory=PseudoInverseOptions)


class NonnegativeQPAllocate(_AllocateBase):
    """Allocate with the bounded minimum-effort QP (the default strategy)."""

    strategy: Literal["nonnegative_qp"] = DEFAULT_STRATEGY
    options: NonnegativeQPOptions = Field(default_factory=NonnegativeQPOptions)


class MinActivationAllocate(_AllocateBase):
    """Allocate with the fewest active muscles."""

    strategy: Literal["min_activation"]
    options: MinActivationOptions = Field(default_factory=MinActivationOptions)


def strategy_union(members: dict[str, Any], default: str | None) -> Any:
    """A union over the ``strategy`` field; ``default`` is used when the field is absent."""

    def pick(v: Any) -> str | None:
        s = v.get("strategy", default) if isinstance(v, dict) else getattr(v, "strategy", None)
        return s if isinstance(s, str) and s in members else None

    return tagged_union("unknown_strategy", members, pick, STRATEGY_MESSAGE)


AllocateRequest = strategy_union(
    {
        "pseudo_inverse": PseudoInverseAllocate,
        "nonnegative_qp": NonnegativeQPAllocate,
        "min_activation": MinActivationAllocate,
    },
    DEFAULT_STRATEGY,
)

ByMuscle = dict[str, float]
Status = Literal[STATUSES]  # type: ignore[valid-type]
BoundCode = Literal["free", "lower", "upper", "below_lower", "above_upper"]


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
    options: dict[str, Any] = Field(description="Options as given in the request (defaults omitted).")
    model: str = Field(description="Eye model name.")
    eye: Eye = Field(description="Eye the model describes.")
    wrap: str = Field(description="Wrap sphere: virtual_globe (each muscle's own, SEE++) or globe.")
    gaze: Gaze | None = Field(description="The gaze used, normalised; null: primary position.")
    tolerance: float = Field(description="Tolerance used, N (see the strategy's tolerance option).")
    solve_time_ms: float = Field(description="Time the strategy spent solving, ms (excludes HTTP and validation).")
    switched_off: list[str] = Field(description="Muscles switched off by redistribution (pseudo_inverse).")
    minimal_sets: list[list[str]] | None = Field(
        None, description="Every minimal muscle set (min_activation with all_sets=true)."
    )
