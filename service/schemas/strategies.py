"""GET /v1/strategies: what each strategy does and which options it takes."""

from __future__ import annotations

from pydantic import Field

from .common import OptionValue, ResponseModel

__all__ = ["StrategiesResponse", "StrategyInfo", "OptionInfo", "GroupInfo"]


class OptionInfo(ResponseModel):
    name: str = Field(description="Option name (a key of the request's options object).")
    type: str = Field(description="Accepted JSON shapes, in words (the request schema has the exact form).")
    default: OptionValue = Field(description="Value used when the option is absent (null: the strategy's own rule, see doc).")
    unit: str = Field(description="Unit of the option's numbers ('' when it has none).")
    doc: str = Field(description="What the option means.")
    kind: str = Field(
        description="Shape of the value: number, integer, bool, choice, per_muscle, axes, muscles, numbers or "
        "muscle_rows (allocator.formulations.KINDS)."
    )
    choices: list[str] | None = Field(None, description="The valid values, when the option takes one of a closed set.")
    ge: float | None = Field(None, description="Every number in the value is ≥ this, in the option's unit (N, …).")
    gt: float | None = Field(None, description="Every number in the value is > this, in the option's unit (N, …).")
    le: float | None = Field(None, description="Every number in the value is ≤ this, in the option's unit (N, …).")
    lt: float | None = Field(None, description="Every number in the value is < this, in the option's unit (N, …).")
    nullable: bool = Field(False, description="null is a valid value.")
    max_items: int | None = Field(None, description="Most items of a list-valued option (count).")


class StrategyInfo(ResponseModel):
    name: str = Field(description="Strategy name (the request's strategy field).")
    description: str = Field(description="The formulation, in one paragraph.")
    options: list[OptionInfo] = Field(description="The strategy's options.")


class GroupInfo(ResponseModel):
    name: str = Field(description="Group name (pseudo_inverse option group).")
    muscles_off: list[str] = Field(description="Muscles the group switches off (paper Table 4).")


class StrategiesResponse(ResponseModel):
    strategies: list[StrategyInfo] = Field(description="Every strategy the server offers.")
    backends: list[str] = Field(description="nonnegative_qp backends installed on this server.")
    groups: list[GroupInfo] = Field(description="The paper's Table 4 muscle groups, by muscle name.")
