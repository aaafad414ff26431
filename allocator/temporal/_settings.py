"""The temporal options of a sequence, parsed and checked once: smoothing ρ, rate limits r, activation
time constants (τ_act, τ_deact), the time steps and the initial forces.

Defaults and their sources:

* ``smoothing`` 0 (today's per-sample answer exactly); dimensionless, relative to the strategy's own
  weights W (the penalty is ½ ρ Σ wᵢ (Fᵢ − Fᵢ,ₜ₋₁)², Härkegård's dynamic control allocation).
* ``rate_limit_N_per_s`` none: no muscle-force slew limit is offered as a default, because no source
  in the project's references gives one for extraocular muscles in LR-equivalent newtons.
* ``activation_ms`` none; the preset ``"upat"`` is (5 ms, 5 ms): the UPAT OpenSim eye model gives every
  muscle (``Millard2012EquilibriumMuscle``) ``activation_time_constant`` 0.005 s and
  ``deactivation_time_constant`` 0.005 s (/work/shared/reference/upat/UPAT_Eye_Model_Passive_Pulleys_v3.osim,
  and :data:`ACTIVATION_PRESETS`).
* ``initial`` forces: the strategy's static answer of the first sample.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._errors import OptionError
from .._model import EyeModel
from .._options import parse_float, per_muscle

__all__ = ["ACTIVATION_PRESETS", "HORIZONS", "TemporalSettings", "parse_settings", "parse_steps", "SMOOTHING_MAX"]

#: Named activation time constants: name → ((τ_act, τ_deact) ms, source).
ACTIVATION_PRESETS: dict[str, tuple[tuple[float, float], str]] = {
    "upat": ((5.0, 5.0), "UPAT OpenSim eye model (Millard2012EquilibriumMuscle activation_time_constant and "
                         "deactivation_time_constant 0.005 s)"),
}
#: The two horizons: ``causal`` (step by step, what a stream or a controller can do) and ``whole``
#: (one QP over every step, offline).
HORIZONS = ("causal", "whole")
#: Largest smoothing accepted (dimensionless); beyond it the previous-force term swamps the effort term
#: by more than the weights' own dynamic range allows for an accurate solve.
SMOOTHING_MAX = 1e6
#: Largest time constant accepted, ms (a minute: longer is no activation dynamics at all).
TAU_MAX_MS = 60_000.0


@dataclass(frozen=True)
class TemporalSettings:
    """The temporal part of a sequence request, resolved for one model.

    ``smoothing`` ρ (dimensionless); ``rate`` r (n,) N/s (inf where unlimited); ``tau_ms`` (τ_act,
    τ_deact) ms or None (no activation dynamics); ``activation_source`` where τ came from."""

    smoothing: float = 0.0
    rate: np.ndarray | None = None
    tau_ms: tuple[float, float] | None = None
    activation_source: str = ""

    @property
    def limited(self) -> bool:
        """Whether any limit couples consecutive steps through a box (rate or activation)."""
        return self.tau_ms is not None or (self.rate is not None and bool(np.isfinite(self.rate).any()))

    @property
    def stateless(self) -> bool:
        """ρ = 0 and no limits: every step is the static problem."""
        return self.smoothing == 0.0 and not self.limited

    def to_dict(self, muscles: Sequence[str]) -> dict[str, Any]:
        rate = None
        if self.rate is not None:
            rate = {m: float(r) for m, r in zip(muscles, self.rate) if math.isfinite(r)}
        return {"smoothing": self.smoothing, "rate_limit_N_per_s": rate,
                "activation_ms": None if self.tau_ms is None else {"activation": self.tau_ms[0],
                                                                   "deactivation": self.tau_ms[1]},
                "activation_source": self.activation_source or None}


def _tau(field: str, v: Any) -> float:
    t = parse_float(field, v, minimum=0.0, strict=True)
    if t > TAU_MAX_MS:
        raise OptionError(field, f"must be ≤ {TAU_MAX_MS:g} ms, got {t:g}")
    return t


def parse_activation(v: Any, field: str = "activation_ms") -> tuple[tuple[float, float] | None, str]:
    """None; a preset name (:data:`ACTIVATION_PRESETS`); one number (τ_act = τ_deact, ms); a pair
    [τ_act, τ_deact]; or ``{"activation": ms, "deactivation": ms}``. Returns ((τ_act, τ_deact), source)."""
    if v is None:
        return None, ""
    if isinstance(v, str):
        if v not in ACTIVATION_PRESETS:
            raise OptionError(field, f"unknown activation preset {v!r}; or give milliseconds", choices=ACTIVATION_PRESETS)
        taus, src = ACTIVATION_PRESETS[v]
        return taus, src
    if isinstance(v, Mapping):
        extra = set(v) - {"activation", "deactivation"}
        if extra or not v:
            raise OptionError(field, f"keys must be 'activation' and 'deactivation' (ms), got {sorted(v)}",
                              choices=("activation", "deactivation"))
        a = _tau(f"{field}.activation", v.get("activation", v.get("deactivation")))
        d = _tau(f"{field}.deactivation", v.get("deactivation", v.get("activation")))
        return (a, d), "options.activation_ms"
    if isinstance(v, (list, tuple, np.ndarray)):
        vals = list(v)
        if len(vals) != 2:
            raise OptionError(field, f"a list must be [activation_ms, deactivation_ms], got {len(vals)} values")
        return (_tau(f"{field}[0]", vals[0]), _tau(f"{field}[1]", vals[1])), "options.activation_ms"
    t = _tau(field, v)
    return (t, t), "options.activation_ms"


def parse_settings(model: EyeModel, *, smoothing: Any = 0.0, rate_limit_N_per_s: Any = None,
                   activation_ms: Any = None) -> TemporalSettings:
    """The temporal options for ``model`` (errors name the field)."""
    rho = parse_float("smoothing", 0.0 if smoothing is None else smoothing, minimum=0.0)
    if not math.isfinite(rho) or rho > SMOOTHING_MAX:
        raise OptionError("smoothing", f"must be a finite number in [0, {SMOOTHING_MAX:g}], got {rho:g}")
    rate = None
    if rate_limit_N_per_s is not None:
        pos = lambda f, x: math.inf if x is None else parse_float(f, x, minimum=0.0, strict=True)  # noqa: E731
        if isinstance(rate_limit_N_per_s, Mapping):
            rate = np.full(model.n_muscles, math.inf)
            for k, x in rate_limit_N_per_s.items():
                rate[model.index(k, f"rate_limit_N_per_s.{k}")] = pos(f"rate_limit_N_per_s.{k}", x)
        else:
            rate = per_muscle("rate_limit_N_per_s", rate_limit_N_per_s, model, math.inf, pos)
    taus, src = parse_activation(activation_ms)
    return TemporalSettings(rho, rate, taus, src)


def parse_steps(n_rows: int, times_s: Any, dt_s: Any, needed: bool, previous_time_s: float | None = None
                ) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(times (N,) s or None, dt (N,) s) from ``times_s`` (strictly increasing) or ``dt_s`` (a number, or
    N − 1 steps). ``dt[0]`` is the step from the state before the first sample (the initial forces, or
    the previous message of a stream at ``previous_time_s``) to the first sample: the first interval
    of the samples (inf for a single sample: no limit can bind). ``needed``: a limit uses dt."""
    if times_s is not None and dt_s is not None:
        raise OptionError("times_s", "give times_s or dt_s, not both")
    if times_s is None and dt_s is None:
        if needed:
            raise OptionError("times_s", "rate and activation limits need the samples' times: give times_s (s) or dt_s (s)")
        return None, None
    if times_s is not None:
        try:
            t = np.asarray(times_s, dtype=float)
        except (TypeError, ValueError):
            raise OptionError("times_s", "must be a list of numbers (s)") from None
        if t.shape != (n_rows,):
            raise OptionError("times_s", f"must have one time per torque ({n_rows}), got shape {list(t.shape)}")
        if not np.isfinite(t).all():
            raise OptionError("times_s", "must be finite")
        d = np.diff(t)
        if (d <= 0).any():
            k = int(np.flatnonzero(d <= 0)[0])
            raise OptionError(f"times_s[{k + 1}]", f"times must increase strictly, got {t[k + 1]:g} s after {t[k]:g} s")
        if previous_time_s is not None and n_rows:
            if not t[0] > previous_time_s:
                raise OptionError("times_s[0]", f"must be after the previous sample's time {previous_time_s:g} s, "
                                                f"got {t[0]:g} s")
            first = t[0] - previous_time_s
        else:
            first = d[0] if d.size else math.inf
        return t, np.concatenate([[first], d]) if n_rows else np.zeros(0)
    if isinstance(dt_s, (int, float, np.floating, np.integer)) and not isinstance(dt_s, bool):
        d = parse_float("dt_s", dt_s, minimum=0.0, strict=True)
        if not math.isfinite(d):
            raise OptionError("dt_s", "must be finite")
        dt = np.full(n_rows, d)
    else:
        try:
            dd = np.asarray(dt_s, dtype=float)
        except (TypeError, ValueError):
            raise OptionError("dt_s", "must be a number (s) or a list of N − 1 steps (s)") from None
        if dd.shape != (max(n_rows - 1, 0),):
            raise OptionError("dt_s", f"a list must have N − 1 = {max(n_rows - 1, 0)} steps, got shape {list(dd.shape)}")
        if not (np.isfinite(dd).all() and (dd > 0).all()):
            raise OptionError("dt_s", "steps must be finite and > 0 s")
        dt = np.concatenate([[dd[0] if dd.size else math.inf], dd])
    base = 0.0 if previous_time_s is None else previous_time_s + dt[0] if n_rows else 0.0
    times = base + np.concatenate([[0.0], np.cumsum(dt[1:])]) if n_rows else np.zeros(0)
    return times, dt
