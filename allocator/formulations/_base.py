"""The strategy interface. Strategies hold options only; building the problem and the diagnostics
shared by every strategy live here."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._bounds import upper_source
from .._errors import OptionError
from .._model import EyeModel
from .._options import OptionSpec, parse_float
from .._problem import AllocationProblem
from .._result import BatchResult

__all__ = ["Strategy", "RawSolution", "TOLERANCE_SPEC", "torque_scale"]

#: The ``tolerance`` option every strategy declares (the base class reads it), in N.
TOLERANCE_SPEC = OptionSpec(
    "tolerance",
    "float",
    1e-9,
    "Force threshold for counting a muscle active (F > tolerance) or at a bound, and the relative "
    "torque tolerance: a residual above tolerance × (1 + ‖T‖) N·mm makes a torque unattainable.",
    unit="N",
    ge=1e-12,
    le=1e-3,
)


def torque_scale(torques: np.ndarray) -> np.ndarray:
    """(N,) scale 1 + ‖T‖ (N·mm) used for relative torque tolerances."""
    return 1.0 + np.linalg.norm(torques, axis=-1)


@dataclass
class RawSolution:
    """What a strategy's solve returns: forces and statuses; the base derives everything else."""

    forces: np.ndarray  # (N, n)
    status: np.ndarray  # (N,) object (str)
    backend: np.ndarray  # (N,) object (str)
    certificate: np.ndarray  # (N,) float, NaN where not checked
    n_reference: int = 0
    switched_off: np.ndarray | None = None
    minimal_sets: list[list[tuple[str, ...]]] | None = None
    extra: dict[str, Any] | None = None


class Strategy:
    """Base class. Subclasses set ``name``, ``description``, ``options_spec`` and implement
    :meth:`resolve` (options → arrays for a model) and :meth:`solve` (problem → :class:`RawSolution`)."""

    name: ClassVar[str]
    description: ClassVar[str]
    options_spec: ClassVar[tuple[OptionSpec, ...]]

    def __init__(self, **options: Any):
        specs = {s.name: s for s in self.options_spec}
        for k, v in options.items():
            if k not in specs:
                raise OptionError(f"options.{k}", f"is not an option of strategy {self.name!r}", choices=sorted(specs))
            specs[k].check(f"options.{k}", v)
        self.options = dict(options)

    @classmethod
    def describe(cls) -> dict[str, Any]:
        return {"name": cls.name, "description": cls.description, "options": [s.to_dict() for s in cls.options_spec]}

    def option(self, name: str) -> Any:
        if name in self.options:
            return self.options[name]
        return next(s.default for s in self.options_spec if s.name == name)

    def tolerance(self) -> float:
        return parse_float("options.tolerance", self.option("tolerance"), minimum=0.0, strict=True)

    # -- to implement ----------------------------------------------------------------------------
    def resolve(self, model: EyeModel) -> dict[str, Any]:
        """Validate options against the model; return arrays (must include 'lower', 'upper', 'weights')."""
        raise NotImplementedError

    def solve(self, problem: AllocationProblem, resolved: dict[str, Any]) -> RawSolution:
        raise NotImplementedError

    # -- shared ------------------------------------------------------------------------------------
    def run(self, problem: AllocationProblem, resolved: dict[str, Any] | None = None) -> BatchResult:
        """Solve and finalise; ``resolved`` is :meth:`resolve`'s output for ``problem.model`` when the
        caller has it already (the API caches it per model and options)."""
        if resolved is None:
            resolved = self.resolve(problem.model)
        t0 = time.perf_counter()
        raw = self.solve(problem, resolved)
        elapsed = time.perf_counter() - t0
        return finalise(self, problem, resolved, raw, elapsed)


def finalise(
    strategy: Strategy, problem: AllocationProblem, resolved: dict[str, Any], raw: RawSolution, elapsed: float
) -> BatchResult:
    """The :class:`BatchResult` of ``raw``: its forces, statuses and certificates with every diagnostic
    (:mod:`._diagnostics`, one compiled pass over the rows)."""
    from ._diagnostics import row_diagnostics  # compiled (numba): imported on first use

    model = problem.model
    F = np.ascontiguousarray(raw.forces, dtype=float)
    tol = strategy.tolerance()
    lower, upper, w = resolved["lower"], resolved["upper"], resolved["weights"]
    d = row_diagnostics(problem.G, F, problem.torques, model.lam, w, lower, upper, tol)
    return BatchResult(
        muscles=model.muscles,
        forces=F,
        tensions=d.tensions,
        torque=problem.torques,
        produced_torque=d.produced,
        residual=d.residual,
        residual_norm=d.residual_norm,
        status=np.asarray(raw.status, dtype=object),
        active=d.active,
        bound_code=d.bound,
        negative=d.negative,
        null_space_forces=d.null,
        internal_load=d.internal,
        co_contraction=d.co,
        co_contraction_index=d.co_idx,
        objective=d.objective,
        certificate=np.asarray(raw.certificate, dtype=float),
        backend=np.asarray(raw.backend, dtype=object),
        strategy=strategy.name,
        options=dict(strategy.options),
        model=model.name,
        eye=model.eye,
        wrap=model.wrap,
        gazes=problem.gazes,
        lower=np.asarray(lower, dtype=float),
        upper=np.asarray(upper, dtype=float),
        tolerance=tol,
        solve_time_s=elapsed,
        n_reference=raw.n_reference,
        switched_off=raw.switched_off,
        minimal_sets=raw.minimal_sets,
        extra=raw.extra or {},
        upper_source=upper_source(strategy.options, model),
    )
