"""Allocation along a time series: force histories with smoothing, rate limits and activation dynamics.

Per step t (F in N, W the strategy's weights, dt from the samples' times)::

    minimise   ½ Σᵢ wᵢ Fᵢ²  +  ½ ρ Σᵢ wᵢ (Fᵢ − Fᵢ,ₜ₋₁)²
    subject to G(gaze_t) F = T_t   (or the lexicographic least residual when unattainable)
               max(lᵢ, Fᵢ,ₜ₋₁ − rᵢ dt, act_lowᵢ) ≤ Fᵢ ≤ min(uᵢ, Fᵢ,ₜ₋₁ + rᵢ dt, act_highᵢ)

Two horizons: ``causal`` (step after step, the loop compiled, :mod:`._causal`) and ``whole`` (one
sparse QP over every step, :mod:`._whole`). ``min_activation`` takes hysteresis instead
(:mod:`._hysteresis`). The box and its limit codes: :mod:`._box`; options, defaults and sources:
:mod:`._settings`. Documentation: docs/temporal.md.
"""

from ._box import LIMIT_CODES, LIMITS
from ._cost import sequence_cost
from ._plot import plot_force_histories
from ._sequence import SequenceResult, SequenceState, allocate_sequence, sequence_strategies, start_sequence
from ._settings import ACTIVATION_PRESETS, HORIZONS, SMOOTHING_MAX, TemporalSettings, parse_activation, parse_settings
from ._whole import WHOLE_BACKENDS, WHOLE_MAX_STEPS

__all__ = [
    "allocate_sequence",
    "start_sequence",
    "SequenceResult",
    "SequenceState",
    "sequence_strategies",
    "LIMITS",
    "LIMIT_CODES",
    "HORIZONS",
    "SMOOTHING_MAX",
    "ACTIVATION_PRESETS",
    "TemporalSettings",
    "parse_settings",
    "parse_activation",
    "WHOLE_BACKENDS",
    "WHOLE_MAX_STEPS",
    "sequence_cost",
    "plot_force_histories",
]
