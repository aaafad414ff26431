"""POST /v1/compare: a handful of torques through several strategies, side by side."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, field_validator
from pydantic_core import PydanticCustomError

from .allocate import AllocationResponse, TargetFields, strategy_union
from .common import TORQUE_FRAME, Eye, Gaze, RequestModel, ResponseModel, Torque
from .options import MinActivationOptions, NonnegativeQPOptions, PseudoInverseOptions

__all__ = ["CompareRequest", "CompareResponse", "CompareEntry", "MAX_COMPARE_TORQUES", "MAX_COMPARE_STRATEGIES"]

MAX_COMPARE_TORQUES = 16
MAX_COMPARE_STRATEGIES = 8

Label = Annotated[
    str,
    Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.:#+\- ]+$",
          description="Name of this entry in the results; default the strategy name (numbered when repeated)."),
]


class PseudoInverseEntry(RequestModel):
    strategy: Literal["pseudo_inverse"]
    options: PseudoInverseOptions = Field(default_factory=PseudoInverseOptions)
    label: Label | None = None


class NonnegativeQPEntry(RequestModel):
    strategy: Literal["nonnegative_qp"]
    options: NonnegativeQPOptions = Field(default_factory=NonnegativeQPOptions)
    label: Label | None = None


class MinActivationEntry(RequestModel):
    strategy: Literal["min_activation"]
    options: MinActivationOptions = Field(default_factory=MinActivationOptions)
    label: Label | None = None


StrategyEntry = strategy_union(
    {"pseudo_inverse": PseudoInverseEntry, "nonnegative_qp": NonnegativeQPEntry, "min_activation": MinActivationEntry},
    None,
)


def _every_strategy() -> list[Any]:
    return [PseudoInverseEntry(strategy="pseudo_inverse"), NonnegativeQPEntry(strategy="nonnegative_qp"),
            MinActivationEntry(strategy="min_activation")]


class CompareRequest(TargetFields):
    """Torques and the strategies to run them through (default: all three with default options)."""

    torques: list[Torque] = Field(
        min_length=1, max_length=MAX_COMPARE_TORQUES,
        description=f"1…{MAX_COMPARE_TORQUES} requested torques [[x, y, z], …], {TORQUE_FRAME}.",
    )
    gaze: Gaze | None = Field(None, description="One gaze for every torque; absent: primary position.")
    strategies: list[StrategyEntry] = Field(  # type: ignore[valid-type]
        default_factory=_every_strategy, min_length=1, max_length=MAX_COMPARE_STRATEGIES,
        description=f"1…{MAX_COMPARE_STRATEGIES} strategies with their options.",
    )

    @field_validator("strategies")
    @classmethod
    def _distinct_labels(cls, v: list[Any]) -> list[Any]:
        seen: set[str] = set()
        for e in v:
            if e.label is not None:
                if e.label in seen:
                    raise PydanticCustomError("duplicate_label", "label {label!r} is used twice", {"label": e.label})
                seen.add(e.label)
        return v


class CompareEntry(ResponseModel):
    """One strategy's results, one allocation per requested torque (same order)."""

    label: str = Field(description="The entry's label.")
    strategy: str = Field(description="Strategy name.")
    options: dict[str, Any] = Field(description="Options as given (defaults omitted).")
    allocations: list[AllocationResponse] = Field(description="One allocation per torque, in request order.")


class CompareResponse(ResponseModel):
    """Results side by side: ``results[k].allocations[i]`` is strategy k on torque i."""

    muscles: list[str] = Field(description="The model's muscle names.")
    model: str = Field(description="Eye model name.")
    eye: Eye = Field(description="Eye the model describes.")
    torques: list[list[float]] = Field(description=f"The requested torques, {TORQUE_FRAME}.")
    results: list[CompareEntry] = Field(description="One entry per requested strategy, in request order.")
