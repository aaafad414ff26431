"""POST /v1/compare: a handful of torques through several strategies, side by side."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import Field, field_validator
from pydantic_core import PydanticCustomError

from .allocate import AllocationResponse, EchoedOptions, TargetFields
from .common import TORQUE_FRAME, Eye, Gaze, RequestModel, ResponseModel, Torque

__all__ = ["CompareFields", "CompareEntryFields", "CompareResponse", "CompareEntry", "MAX_COMPARE_TORQUES",
           "MAX_COMPARE_STRATEGIES"]

MAX_COMPARE_TORQUES = 16
MAX_COMPARE_STRATEGIES = 8

Label = Annotated[
    str,
    Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.:#+\- ]+$",
          description="Name of this entry in the results; default the strategy name (numbered when repeated)."),
]


class CompareEntryFields(RequestModel):
    """The fields of a compare entry besides ``strategy`` and ``options`` (see :mod:`service.schemas.requests`)."""

    label: Label | None = None


class CompareFields(TargetFields):
    """The fields of a compare request besides ``strategies``, whose entries are generated per strategy
    (:mod:`service.schemas.requests`)."""

    torques: list[Torque] = Field(
        min_length=1, max_length=MAX_COMPARE_TORQUES,
        description=f"1…{MAX_COMPARE_TORQUES} requested torques [[x, y, z], …], {TORQUE_FRAME}.",
    )
    gaze: Gaze | None = Field(None, description="One gaze for every torque; absent: primary position.")
    @field_validator("strategies", check_fields=False)
    @classmethod
    def _distinct_labels(cls, v: list[Any]) -> list[Any]:
        seen: set[str] = set()
        for e in v:
            if e.label is not None:
                if e.label in seen:
                    # PydanticCustomError fills {label} only (no format spec or conversion): quote it here.
                    raise PydanticCustomError("duplicate_label", "label {label} is used twice", {"label": repr(e.label)})
                seen.add(e.label)
        return v


class CompareEntry(ResponseModel):
    """One strategy's results, one allocation per requested torque (same order)."""

    label: str = Field(description="The entry's label.")
    strategy: str = Field(description="Strategy name.")
    options: EchoedOptions = Field(description="Options as given (defaults omitted).")
    allocations: list[AllocationResponse] = Field(description="One allocation per torque, in request order.")


class CompareResponse(ResponseModel):
    """Results side by side: ``results[k].allocations[i]`` is strategy k on torque i."""

    muscles: list[str] = Field(description="The model's muscle names.")
    model: str = Field(description="Eye model name.")
    eye: Eye = Field(description="Eye the model describes.")
    torques: list[list[float]] = Field(description=f"The requested torques, {TORQUE_FRAME}.")
    results: list[CompareEntry] = Field(description="One entry per requested strategy, in request order.")
