"""Strategy options, one model per strategy; muscles addressed by name.

Defaults are the library's (read from ``allocator.strategies()``, not repeated here). The numeric
ranges are the service's sanity limits, wider than any physiological use: forces within 0…100 N
(the strongest muscle pulls 1.574 N), weights within 1e-6…1e6, tolerance within 1e-12…1e-3 N.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, StrictBool

import allocator
from allocator import GROUPS

from .common import MuscleName, RequestModel, finite, tagged_union

__all__ = [
    "PseudoInverseOptions",
    "NonnegativeQPOptions",
    "MinActivationOptions",
    "AxisWeights",
    "STRATEGY_NAMES",
    "BACKENDS",
    "METHODS",
    "FORCE_LIMIT_N",
]

#: Upper end of every force-valued option, N (about 60 × the strongest muscle's maximum force).
FORCE_LIMIT_N = 100.0
WEIGHT_MIN, WEIGHT_MAX = 1e-6, 1e6
STRATEGY_NAMES = ("pseudo_inverse", "nonnegative_qp", "min_activation")
#: Every backend the library knows; one not installed on the server is a 422 naming the installed ones.
BACKENDS = ("active_set", "clarabel", "osqp", "daqp", "quadprog", "cvxpy")
METHODS = ("auto", "enumerate", "milp")


def _default(strategy: str, option: str) -> Any:
    for s in allocator.strategies():
        if s["name"] == strategy:
            for o in s["options"]:
                if o["name"] == option:
                    return o["default"]
    raise KeyError(f"{strategy}.{option}")  # pragma: no cover - a renamed library option


def _scalar_or_mapping(v: Any) -> str | None:
    if isinstance(v, dict):
        return "per_muscle_mapping"
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return "per_muscle_scalar"
    return None


def per_muscle(description: str, **bounds: float) -> Any:
    """A number for every muscle, or ``{muscle name: number}`` (muscles not named keep the default)."""
    num = finite(**bounds)
    return Annotated[
        tagged_union(
            "per_muscle",
            {"per_muscle_scalar": num, "per_muscle_mapping": dict[MuscleName, num]},
            _scalar_or_mapping,
            "must be a number (for every muscle) or an object {muscle name: number}",
        ),
        Field(description=description),
    ]


Tolerance = Annotated[
    finite(ge=1e-12, le=1e-3),
    Field(
        description="N. Force threshold for counting a muscle active or at a bound; also the relative torque "
        "tolerance: a residual above tolerance × (1 + ‖T‖) N·mm makes a torque unattainable. 1e-12…1e-3."
    ),
]
Lower = per_muscle(
    "Lower force bound F (N, LR-equivalent activation force), ≥ 0 (muscles only pull), ≤ 100.", ge=0.0, le=FORCE_LIMIT_N
)
Upper = per_muscle(
    "Upper force bound F (N, LR-equivalent; default 1.471 N, the LR's maximum force = 100 % activation), 0…100.",
    ge=0.0, le=FORCE_LIMIT_N,
)
Weights = per_muscle(
    "Effort weights wᵢ in Σ wᵢFᵢ² (1/N²), 1e-6…1e6.", ge=WEIGHT_MIN, le=WEIGHT_MAX
)
AxisWeight = finite(ge=WEIGHT_MIN, le=WEIGHT_MAX)


class AxisWeights(RequestModel):
    """Per-axis weights of the torque error (1/(N·mm)²); axes not named keep weight 1."""

    x: AxisWeight | None = Field(None, description="Weight of the x (elevation) error, 1/(N·mm)², 1e-6…1e6.")
    y: AxisWeight | None = Field(None, description="Weight of the y (extorsion) error, 1/(N·mm)², 1e-6…1e6.")
    z: AxisWeight | None = Field(None, description="Weight of the z (adduction) error, 1/(N·mm)², 1e-6…1e6.")


def _scalar_or_axes(v: Any) -> str | None:
    if isinstance(v, (dict, AxisWeights)):
        return "axis_mapping"
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return "axis_scalar"
    return None


AxisWeightsOption = Annotated[
    tagged_union(
        "axis_weights",
        {"axis_scalar": AxisWeight, "axis_mapping": AxisWeights},
        _scalar_or_axes,
        "must be a number (for every axis) or an object {x, y, z}",
    ),
    Field(
        description="Weights aₖ (1/(N·mm)², head-frame axes) of the torque error Σ aₖ(GF − T)ₖ² minimised first "
        "when T is unattainable; a number for all axes or {x, y, z}; 1e-6…1e6."
    ),
]


class _BoundedOptions(RequestModel):
    lower: Lower = _default("nonnegative_qp", "lower")
    upper: Upper = _default("nonnegative_qp", "upper")
    weights: Weights = _default("nonnegative_qp", "weights")
    axis_weights: AxisWeightsOption = _default("nonnegative_qp", "axis_weights")
    tolerance: Tolerance = _default("nonnegative_qp", "tolerance")


class NonnegativeQPOptions(_BoundedOptions):
    """Minimum effort Σ wᵢFᵢ² with G F = T and lower ≤ F ≤ upper (least torque error first when T is
    unattainable)."""

    backend: Literal[BACKENDS] = Field(  # type: ignore[valid-type]
        _default("nonnegative_qp", "backend"),
        description="QP solver; GET /v1/strategies lists those installed on this server.",
    )


class MinActivationOptions(_BoundedOptions):
    """Fewest active muscles within the bounds; ties broken by least Σ wᵢFᵢ²."""

    all_sets: StrictBool = Field(_default("min_activation", "all_sets"), description="Also return every minimal muscle set.")
    method: Literal[METHODS] = Field(  # type: ignore[valid-type]
        _default("min_activation", "method"), description="Exact search: enumeration, MILP (HiGHS), or auto."
    )


ARow = Annotated[
    dict[MuscleName, finite(ge=-1000.0, le=1000.0)],
    Field(min_length=1, description="One row of A: {muscle name: coefficient (dimensionless, |a| ≤ 1000)}."),
]


class PseudoInverseOptions(RequestModel):
    """F = B⁺[T; α] + (I − B⁺B)ε, B = [G; A] (paper Eqs. 6–9); negative forces are reported, never clipped."""

    epsilon: per_muscle(  # type: ignore[valid-type]
        "Null-space vector ε of Eq. 6/9 (N, LR-equivalent), |ε| ≤ 100.", ge=-FORCE_LIMIT_N, le=FORCE_LIMIT_N
    ) = _default("pseudo_inverse", "epsilon")
    group: Literal[GROUPS] | None = Field(  # type: ignore[valid-type]
        _default("pseudo_inverse", "group"),
        description="A Table 4 muscle group of the paper: its three other muscles are switched off.",
    )
    muscles_off: Annotated[list[MuscleName], Field(max_length=6)] = Field(
        default_factory=lambda: list(_default("pseudo_inverse", "muscles_off")),
        description="Muscles constrained to zero force (rows eᵢᵀ of A, α = 0).",
    )
    A: Annotated[list[ARow], Field(min_length=1, max_length=6)] | None = Field(
        _default("pseudo_inverse", "A"), description="Extra constraint rows of A F = α (paper Eq. 7), by muscle name; coefficients dimensionless."
    )
    alpha: Annotated[list[finite(ge=-FORCE_LIMIT_N, le=FORCE_LIMIT_N)], Field(min_length=1, max_length=6)] | None = Field(
        _default("pseudo_inverse", "alpha"),
        description="Right-hand side α of A F = α (N), one per row of A; default zeros. |α| ≤ 100.",
    )
    redistribute: StrictBool = Field(
        _default("pseudo_inverse", "redistribute"),
        description="Switch off the most negative muscle and solve again until all forces are ≥ −tolerance.",
    )
    upper: per_muscle(  # type: ignore[valid-type]
        "Force above which the status is above_maximum (N, LR-equivalent; default 1.471 N), > 0, ≤ 100.",
        gt=0.0, le=FORCE_LIMIT_N,
    ) = _default("pseudo_inverse", "upper")
    tolerance: Tolerance = _default("pseudo_inverse", "tolerance")
