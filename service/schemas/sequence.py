"""POST /v1/allocate/sequence and the stream's ``temporal`` config: a time series of torques allocated
with smoothing, rate limits and activation dynamics (docs/temporal.md)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from allocator.temporal import HORIZONS, LIMITS, SMOOTHING_MAX

from .batch import BatchFields, BatchResponse
from .common import RequestModel, ResponseModel

__all__ = ["TemporalConfig", "SequenceFields", "SequenceResponse", "TemporalUsed", "ActivationUsed"]

Milliseconds = Annotated[float, Field(gt=0, le=60_000)]


class TemporalConfig(RequestModel):
    """The temporal options of a sequence (each as in ``allocator.allocate_sequence``)."""

    smoothing: float = Field(0.0, ge=0, le=SMOOTHING_MAX, description="ρ ≥ 0, dimensionless: the weight of "
                             "½ ρ Σ wᵢ (Fᵢ − Fᵢ,ₜ₋₁)² relative to the strategy's effort; 0 = each sample on its own.")
    rate_limit_N_per_s: Annotated[float, Field(gt=0)] | dict[str, Annotated[float, Field(gt=0)]] | None = Field(
        None, description="Force-rate limit r, N/s (LR-equivalent): one for every muscle or {muscle: N/s}; "
        "none by default.")
    activation_ms: Milliseconds | Annotated[list[Milliseconds], Field(min_length=2, max_length=2)] | \
        dict[Literal["activation", "deactivation"], Milliseconds] | Literal["upat"] | None = Field(
            None, description="First-order activation dynamics: τ ms (both), [τ_act, τ_deact] ms, "
            "{activation, deactivation} ms, or 'upat' (5 ms, 5 ms: the UPAT OpenSim eye model); none by default.")


class SequenceFields(BatchFields):
    """The fields of a sequence request besides ``strategy`` and ``options``."""

    times_s: list[float] | None = Field(None, description="Time of each sample, s, strictly increasing (same "
                                        "length as torques); or give dt_s. Needed by rate and activation limits.")
    dt_s: Annotated[float, Field(gt=0)] | None = Field(None, description="Constant sample interval, s (exclusive "
                                                       "with times_s).")
    temporal: TemporalConfig = Field(default_factory=TemporalConfig, description="Smoothing and limits.")
    initial: dict[str, Annotated[float, Field(ge=0)]] | None = Field(
        None, description="Forces before the first sample, N per muscle (absent muscles 0 N); default: the static "
        "answer of the first sample.")
    horizon: Literal[HORIZONS] = Field(  # type: ignore[valid-type]
        "causal", description="'causal': step after step (as a stream or a controller); 'whole': one QP over "
        "every step (offline, zero lag).")


class ActivationUsed(ResponseModel):
    """The activation time constants used, ms."""

    activation: float = Field(description="τ_act, ms.")
    deactivation: float = Field(description="τ_deact, ms.")


class TemporalUsed(ResponseModel):
    """The temporal options as resolved (allocator.temporal's TemporalSettings.to_dict)."""

    smoothing: float = Field(description="ρ, dimensionless.")
    rate_limit_N_per_s: dict[str, float] | None = Field(description="Force-rate limit per limited muscle, N/s "
                                                        "(LR-equivalent); null: none.")
    activation_ms: ActivationUsed | None = Field(description="Activation dynamics; null: none.")
    activation_source: str | None = Field(description="Where the activation constants come from (a preset's "
                                          "reference); null for user values or none.")


class SequenceResponse(BatchResponse):
    """The batch answer plus, per step, which limit bounds each muscle."""

    limits: list[dict[str, Literal[LIMITS]]] = Field(  # type: ignore[valid-type]
        description="Per step, {muscle: limit} for the muscles a limit bounds: rate, activation, upper, lower.")
    switched: list[bool] = Field(description="Per step, whether the active set differs from the previous step's.")
    switches: int = Field(description="Number of active-set changes (count).")
    horizon: str = Field(description="The horizon used.")
    temporal: TemporalUsed = Field(description="The temporal options as resolved (rates per muscle, N/s).")
