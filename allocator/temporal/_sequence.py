"""``allocate_sequence``: a time series of torques allocated with smoothing, rate limits and
activation dynamics (causal or whole horizon), and its result."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from .._api import _resolved, resolve_model
from .._errors import OptionError, UnknownStrategyError
from .._model import EyeModel
from .._options import per_muscle
from .._problem import AllocationProblem, build_problem
from .._result import BatchResult
from ..formulations import DEFAULT_STRATEGY, STRATEGIES
from ..formulations._base import RawSolution, finalise
from ._box import LIMIT_CODES, LIMITS, limit_codes
from ._causal import CausalProblem, run_causal
from ._hysteresis import hysteresis
from ._settings import HORIZONS, TemporalSettings, parse_settings, parse_steps
from ._whole import WHOLE_BACKENDS, solve_whole

__all__ = ["allocate_sequence", "SequenceResult", "sequence_strategies", "SequenceState", "start_sequence"]


def sequence_strategies(kind: str | None = None) -> tuple[str, ...]:
    """The registered strategies a sequence takes (each declares how: :attr:`Strategy.sequence`,
    ``"qp"`` with every temporal option, ``"hysteresis"`` on its minimal sets, whose forces are not a
    QP's, so smoothing and limits do not apply); with ``kind``, those of that kind only."""
    return tuple(name for name, cls in STRATEGIES.items()
                 if cls.sequence is not None and (kind is None or cls.sequence == kind))


def _kind(strategy: Any, where: str) -> str:
    cls = STRATEGIES.get(strategy) if isinstance(strategy, str) else None
    if cls is None or cls.sequence is None:
        raise UnknownStrategyError("strategy", f"{where} does not take strategy {strategy!r}",
                                   choices=sequence_strategies())
    return cls.sequence


@dataclass(frozen=True, eq=False)
class SequenceResult:
    """A sequence's answer: ``batch`` (every per-step result, as :func:`allocator.allocate_batch`'s),
    ``limit_code`` (N, n) int8 into :data:`LIMIT_CODES` (per muscle and step, which limit bounds it:
    ``rate``, ``activation``, ``upper``, ``lower``, or "" when the force is inside its box),
    ``switched`` (N,) bool (the active set differs from the previous step's; step 0 is compared with
    the initial forces), ``times_s`` (N,) s or None, ``dt_s`` (N,) s or None, ``initial`` (n,) N,
    ``horizon`` and the resolved ``settings``."""

    batch: BatchResult
    limit_code: np.ndarray
    switched: np.ndarray
    times_s: np.ndarray | None
    dt_s: np.ndarray | None
    initial: np.ndarray
    horizon: str
    settings: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.batch)

    @property
    def muscles(self) -> tuple[str, ...]:
        return self.batch.muscles

    @property
    def forces(self) -> np.ndarray:
        """(N, n) N, LR-equivalent."""
        return self.batch.forces

    @property
    def status(self) -> np.ndarray:
        return self.batch.status

    @property
    def switches(self) -> int:
        """Number of active-set changes along the sequence."""
        return int(self.switched.sum())

    @cached_property
    def limited(self) -> dict[str, np.ndarray]:
        """Limit label → (N, n) bool: the muscles that limit bounds at each step."""
        return {name: self.limit_code == k for k, name in enumerate(LIMIT_CODES) if name}

    @cached_property
    def limits(self) -> np.ndarray:
        """(N, n) object: the label of :attr:`limit_code` ("" where none)."""
        return np.array(LIMIT_CODES, dtype=object)[self.limit_code]

    @property
    def limited_steps(self) -> np.ndarray:
        """(N,) bool: a rate or activation limit binds some muscle at the step."""
        return ((self.limit_code == LIMIT_CODES.index("rate")) | (self.limit_code == LIMIT_CODES.index("activation"))).any(axis=1)

    def to_dict(self) -> dict[str, Any]:
        d = self.batch.to_dict()
        d["limits"] = [{m: lab for m, lab in zip(self.muscles, row) if lab} for row in self.limits.tolist()]
        d["switched"] = self.switched.tolist()
        d["switches"] = self.switches
        d["times_s"] = None if self.times_s is None else self.times_s.tolist()
        d["initial"] = dict(zip(self.muscles, self.initial.tolist()))
        d["horizon"] = self.horizon
        d["temporal"] = self.settings
        return d


def _fml(model: EyeModel) -> np.ndarray:
    """F_max/λ (n,) N: the LR-equivalent force of full activation of each muscle."""
    return np.asarray(model.max_force, dtype=float) / np.asarray(model.lam, dtype=float)


def _initial(value: Any, model: EyeModel, static_first: np.ndarray, l: np.ndarray, u: np.ndarray,
             settings: TemporalSettings) -> np.ndarray:
    if value is None:
        return static_first
    F0 = per_muscle("initial", value, model, 0.0)
    hi = np.minimum(u, _fml(model)) if settings.tau_ms is not None else u
    for i, m in enumerate(model.muscles):
        if not (np.isfinite(F0[i]) and l[i] - 1e-12 <= F0[i] <= hi[i] + 1e-12):
            raise OptionError(f"initial.{m}", f"must be within the bounds [{l[i]:g}, {hi[i]:g}] N, got {F0[i]:g} N")
    return np.clip(F0, l, hi)


class SequenceState:
    """What a causal sequence carries from one call to the next (a stream's connection): the last
    forces (n,) N, the warm-start set, the last sample's time (s) and the step count."""

    def __init__(self, model: EyeModel, strategy: str, options: dict[str, Any], settings: TemporalSettings):
        self.model, self.strategy, self.options, self.settings = model, strategy, dict(options), settings
        self.forces: np.ndarray | None = None
        self.nu: np.ndarray | None = None
        self.time_s: float | None = None
        self.steps = 0

    def reset(self) -> None:
        self.forces = self.nu = self.time_s = None
        self.steps = 0

    def copy(self) -> SequenceState:
        """An independent copy (the model, strategy options and settings are shared: they are never
        changed): a caller that must keep the state as it was if a step fails works on the copy and
        keeps it only on success."""
        c = SequenceState.__new__(SequenceState)
        c.__dict__.update(self.__dict__)
        c.options = dict(self.options)
        c.forces = None if self.forces is None else self.forces.copy()
        c.nu = None if self.nu is None else self.nu.copy()
        return c


def start_sequence(*, strategy: str = DEFAULT_STRATEGY, model: EyeModel | str | None = None, eye: str | None = None,
                   smoothing: Any = 0.0, rate_limit_N_per_s: Any = None, activation_ms: Any = None,
                   **strategy_options: Any) -> SequenceState:
    """A causal sequence to continue call after call (:func:`allocate_sequence` with ``state=``);
    checked here so that a stream rejects a bad configuration before its first sample."""
    m = resolve_model(model, eye)
    if STRATEGIES.get(strategy) is None or STRATEGIES[strategy].sequence != "qp":
        qp = sequence_strategies("qp")
        raise UnknownStrategyError("strategy", f"a continued (streamed) sequence takes {', '.join(qp)}, got {strategy!r}",
                                   choices=qp)
    _resolved(strategy, strategy_options, m)
    s = parse_settings(m, smoothing=smoothing, rate_limit_N_per_s=rate_limit_N_per_s, activation_ms=activation_ms)
    return SequenceState(m, strategy, strategy_options, s)


def allocate_sequence(
    torques: Any,
    *,
    gazes: Any = None,
    times_s: Any = None,
    dt_s: Any = None,
    strategy: str = DEFAULT_STRATEGY,
    model: EyeModel | str | None = None,
    eye: str | None = None,
    smoothing: Any = 0.0,
    rate_limit_N_per_s: Any = None,
    activation_ms: Any = None,
    initial: Any = None,
    horizon: str = "causal",
    whole_backend: str = "clarabel",
    state: SequenceState | None = None,
    **strategy_options: Any,
) -> SequenceResult:
    """Allocate a time series of torques (N, 3) N·mm, step t knowing step t − 1.

    Per step (W the strategy's weights; the box of :mod:`allocator.temporal`)::

        minimise ½ Σ wᵢFᵢ² + ½ ρ Σ wᵢ (Fᵢ − Fᵢ,ₜ₋₁)²  s.t.  G F = T (else the least residual first),
                 max(lᵢ, Fᵢ,ₜ₋₁ − rᵢ dt, act_lowᵢ) ≤ Fᵢ ≤ min(uᵢ, Fᵢ,ₜ₋₁ + rᵢ dt, act_highᵢ)

    ``gazes`` as :func:`allocator.allocate_batch`; ``times_s`` (N,) s strictly increasing or ``dt_s``
    (s, a number or N − 1 steps) — needed by rate and activation limits; ``smoothing`` ρ ≥ 0
    (dimensionless, relative to the strategy's weights; 0 = the static answer); ``rate_limit_N_per_s``
    r (N/s, a number or ``{muscle: N/s}``; none by default); ``activation_ms`` τ (ms: a number, [τ_act,
    τ_deact], ``{"activation", "deactivation"}`` or the preset ``"upat"`` = 5 ms, 5 ms); ``initial``
    forces before the first sample (N, per muscle; default the static answer of the first sample);
    ``horizon`` ``"causal"`` (compiled step loop, warm-started) or ``"whole"`` (one sparse QP,
    ``whole_backend`` clarabel or osqp); ``state`` continues a :func:`start_sequence` (causal only).
    ``min_activation`` takes hysteresis on its minimal sets and no other temporal option.
    """
    if state is not None:
        m, strategy, strategy_options, settings = state.model, state.strategy, state.options, state.settings
    else:
        m = resolve_model(model, eye)
        _kind(strategy, "allocate_sequence")
        settings = parse_settings(m, smoothing=smoothing, rate_limit_N_per_s=rate_limit_N_per_s,
                                  activation_ms=activation_ms)
    if horizon not in HORIZONS:
        raise OptionError("horizon", f"unknown horizon {horizon!r}", choices=HORIZONS)
    if state is not None and horizon != "causal":
        raise OptionError("horizon", "a continued sequence is causal", choices=("causal",))
    strat, resolved, _ = _resolved(strategy, strategy_options, m)
    problem = build_problem(m, torques, gazes)
    N, n = problem.torques.shape[0], m.n_muscles
    prev_t = state.time_s if state is not None else None
    times, dt = parse_steps(N, times_s, dt_s, settings.limited, prev_t)
    if _kind(strategy, "allocate_sequence") == "hysteresis":
        if not settings.stateless:
            qp = sequence_strategies("qp")
            raise OptionError("smoothing", f"{strategy} takes hysteresis only: smoothing, rate_limit_N_per_s and "
                                           f"activation_ms apply to {', '.join(qp)}", choices=qp)
        if initial is not None:
            raise OptionError("initial", "min_activation's hysteresis starts from the first sample's minimal set")
        raw, switched = hysteresis(strat, problem, resolved)
        batch = finalise(strat, problem, resolved, raw, 0.0)
        return SequenceResult(batch, np.zeros((N, n), dtype=np.int8), switched, times, dt, batch.forces[0].copy()
                              if N else np.zeros(n), horizon, settings.to_dict(m.muscles))
    if state is not None and initial is not None:
        raise OptionError("initial", "a continued sequence starts from its previous forces")
    l, u, w, a = resolved["lower"], resolved["upper"], resolved["weights"], resolved["axis_weights"]
    tol = strat.tolerance()
    fml = _fml(m)
    rate = settings.rate if settings.rate is not None else np.full(n, math.inf)
    tau_s = None if settings.tau_ms is None else (settings.tau_ms[0] / 1e3, settings.tau_ms[1] / 1e3)
    if N == 0:
        raise OptionError("torques", "a sequence needs at least one torque")
    if state is not None and state.forces is not None:
        F0, nu = state.forces, state.nu
    else:
        first = AllocationProblem(m, problem.torques[:1], problem.G[:1], None)
        static_first = strat.run(first, resolved).forces[0]
        if settings.tau_ms is not None:
            static_first = np.minimum(static_first, fml)
        F0 = _initial(initial, m, static_first, l, u, settings)
        nu = None
    dtv = np.full(N, math.inf) if dt is None else dt
    if horizon == "causal":
        cp = CausalProblem(problem.G, problem.torques, dtv, w, l, u, a, tol, settings.smoothing, rate, fml, tau_s,
                           resolved.get("backend", "dual_newton"))
        F, status, backend, cert, codes, nu_out, elapsed = run_causal(cp, F0, nu)
    else:
        if whole_backend not in WHOLE_BACKENDS:
            raise OptionError("whole_backend", f"unknown whole-horizon solver {whole_backend!r}", choices=WHOLE_BACKENDS)
        F, status, backend, cert, elapsed = solve_whole(problem.G, problem.torques, dtv, w, l, u, a, tol,
                                                        settings.smoothing, rate, fml, tau_s, F0, whole_backend)
        nu_out = None
        codes = limit_codes(F, F0, dtv, l, u, rate, fml, tau_s, tol)
    raw = RawSolution(forces=F, status=status, backend=backend, certificate=cert)
    batch = finalise(strat, problem, resolved, raw, elapsed)
    active = F > tol
    prev_active = F0 > tol
    switched = np.concatenate([[bool((active[0] != prev_active).any())], (active[1:] != active[:-1]).any(axis=1)])
    if state is not None:
        state.forces, state.nu = F[-1].copy(), nu_out
        state.time_s = None if times is None else float(times[-1])
        state.steps += N
    return SequenceResult(batch, codes, switched, times, dt, np.array(F0, dtype=float), horizon,
                          settings.to_dict(m.muscles))
