"""The strategy interface. Strategies hold options only; building the problem and the diagnostics
shared by every strategy live here (results: :mod:`._results`).

A strategy owns its whole contract: its options (:attr:`Strategy.options_spec`), its batched solve
(:meth:`Strategy.solve`) and its fast path for one request (:meth:`Strategy.fast_path`, or none);
nothing outside the strategy's module names it."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

import numpy as np

from .._errors import OptionError
from .._model import EyeModel
from .._options import OptionSpec, parse_float
from .._problem import AllocationProblem
from .._result import BatchResult
from ._cost import FIXED_BYTES, FIXED_S, Cost, result_bytes
from ._one_row import FastRequest
from ._results import batch_result

__all__ = ["Strategy", "RawSolution", "FastAnswer", "FastRequest", "TOLERANCE_SPEC", "torque_scale", "Cost"]

#: The base class's conservative per-row price for a strategy that declares none: 1 ms per row at six
#: muscles (30x the QP engine's), growing with n³ (a dense solve per row), and four result sizes of memory.
DEFAULT_ROW_S = 1e-3

#: The ``tolerance`` option every strategy declares (the base class reads it), in N.
TOLERANCE_SPEC = OptionSpec(
    "tolerance",
    "float",
    1e-9,
    "Force threshold for counting a muscle active (F > tolerance) or at a bound, and the relative "
    "torque tolerance: a residual above tolerance × ‖T‖ N·mm (plus rounding) makes a torque unattainable.",
    unit="N",
    ge=1e-12,
    le=1e-3,
)


def torque_scale(torques: np.ndarray) -> np.ndarray:
    """(N,) ‖T‖ (N·mm), the scale of the relative torque tolerance tol × ‖T‖ (scale-aware: see
    :func:`allocator._certify.torque_tolerance`, to which callers add the rounding of their forces)."""
    return np.linalg.norm(torques, axis=-1)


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


class FastAnswer(NamedTuple):
    """What a strategy's fast path returns for one request; the one result builder
    (:mod:`._results`) derives every diagnostic, as for a batch's :class:`RawSolution`."""

    forces: list[float]  # (n,) N, in model.muscles order
    status: str  # one of allocator._result.STATUSES
    backend: str  # which solver answered
    certificate: float = math.nan  # N·mm, largest optimality-condition violation found (NaN: not checked)
    minimal_sets: list[tuple[str, ...]] | None = None
    extra: dict[str, float] | None = None  # the row's value of each of RawSolution.extra's (N,) arrays


class Strategy:
    """Base class. Subclasses set ``name``, ``description``, ``options_spec`` and implement
    :meth:`resolve` (options → arrays for a model) and :meth:`solve` (problem → :class:`RawSolution`)."""

    name: ClassVar[str]
    description: ClassVar[str]
    options_spec: ClassVar[tuple[OptionSpec, ...]]
    #: The answer of each row is the optimum of a problem posed over the box lower ≤ F ≤ upper and
    #: nothing else of the box: a smaller box that still contains the answer has the same answer (a
    #: smaller feasible set that contains the optimum keeps it optimal, the lexicographic least
    #: residual too). A caller whose box varies by row may then solve with a wider box and keep every
    #: row whose answer lies in its own box (:mod:`allocator.recording.allocation`). Declared by the
    #: strategy; False by default (e.g. a status that depends on the box, or bounds on activations).
    box_optimal: ClassVar[bool] = False
    #: :meth:`solve` takes ``resolved["lower"]``/``resolved["upper"]`` of shape (N, n), one box per
    #: row (then :meth:`run_in_boxes` answers in one batch). Declared by the strategy; False by default.
    row_boxes: ClassVar[bool] = False
    #: How :func:`allocator.temporal.allocate_sequence` runs this strategy along a time series:
    #: ``"qp"`` — its weighted QP (weights W, bounds) with the previous-solution penalty ρ and the
    #: rate/activation box of each step (smoothing, rate limits, activation dynamics, both horizons,
    #: streams); ``"hysteresis"`` — each step's answer keeps the previous step's set while it still
    #: produces the torque (no other temporal option); None — not offered. Declared by the strategy.
    sequence: ClassVar[str | None] = None

    def __init__(self, **options: Any):
        specs = {s.name: s for s in self.options_spec}
        for k, v in options.items():
            if k not in specs:
                raise OptionError(f"options.{k}", f"is not an option of strategy {self.name!r}", choices=sorted(specs))
            specs[k].check(f"options.{k}", v)
        self.options = dict(options)

    @classmethod
    def describe(cls) -> dict[str, Any]:
        """Name, description and options (``allocator.strategies()``); a ``backend`` option lists the
        choices :meth:`installed_backends` gives."""
        d = {"name": cls.name, "description": cls.description, "options": [s.to_dict() for s in cls.options_spec]}
        installed = cls.installed_backends()
        if installed is not None:
            for o in d["options"]:
                if o["name"] == "backend":
                    o["choices"] = list(installed)
        return d

    @classmethod
    def installed_backends(cls) -> tuple[str, ...] | None:
        """The values of the strategy's ``backend`` option usable on this machine (``None``: no such
        option, or its declared choices). Each strategy's backend names are its own."""
        return None

    def option(self, name: str) -> Any:
        if name in self.options:
            return self.options[name]
        return next(s.default for s in self.options_spec if s.name == name)

    def tolerance(self) -> float:
        return parse_float("options.tolerance", self.option("tolerance"), minimum=0.0, strict=True)

    def cost(self, n_rows: int, n_muscles: int) -> Cost:
        """Upper estimate of :meth:`run` on ``n_rows`` torques and an ``n_muscles``-muscle model with
        these options: CPU seconds and peak memory (:mod:`._cost`). Read by the service's cost gate
        before anything is validated, so it must not fail on options :meth:`resolve` would refuse
        (price them as the defaults). This default is deliberately high — 1 ms per row at six muscles,
        growing as n³ — so that a strategy that does not declare its own is not under-priced;
        override it next to the algorithm."""
        growth = max(1.0, (n_muscles / 6.0) ** 3)
        return Cost(FIXED_S + n_rows * DEFAULT_ROW_S * growth, FIXED_BYTES + 4 * result_bytes(n_rows, n_muscles))

    # -- to implement ----------------------------------------------------------------------------
    def resolve(self, model: EyeModel) -> dict[str, Any]:
        """Validate options against the model; return arrays (must include 'lower', 'upper', 'weights')."""
        raise NotImplementedError

    def solve(self, problem: AllocationProblem, resolved: dict[str, Any]) -> RawSolution:
        raise NotImplementedError

    # -- optional: a fast path for one request -----------------------------------------------------
    def fast_path(self, request: FastRequest, scalars: dict[str, Any]) -> FastAnswer | None:
        """The answer for one request by plain-float arithmetic (no batch machinery), or ``None`` to
        decline it (then the batched :meth:`solve` answers, with the same result). ``scalars`` is
        :meth:`fast_scalars`'s form of the resolved options. A strategy that overrides this must give
        what :meth:`solve` gives for that row (forces to 1e-12 N, status, backend, certificate,
        minimal sets, extras); ``tests/allocator/test_result_paths.py`` checks it for every registered
        strategy. The default declines every request."""
        return None

    @classmethod
    def has_fast_path(cls) -> bool:
        """Whether the strategy declares a fast path (overrides :meth:`fast_path`)."""
        return cls.fast_path is not Strategy.fast_path

    def fast_scalars(self, resolved: dict[str, Any]) -> dict[str, Any]:
        """The resolved options in the fast path's form (computed once per cached resolution):
        ``resolved``'s entries plus ``_tol``, ``_w``/``_l``/``_u`` (weights 1/N², bounds N as float
        lists) with read-only float64 copies ``_w_array``/``_l_array``/``_u_array`` and ``_any_l``.
        A strategy extends it (``super().fast_scalars(resolved)``) with what its own fast path needs."""
        out = dict(resolved)
        out["_tol"] = self.tolerance()
        for key, src in (("_w", "weights"), ("_l", "lower"), ("_u", "upper")):
            out[key] = [float(x) for x in np.asarray(resolved[src])]
            arr = np.array(out[key], dtype=np.float64)
            arr.setflags(write=False)  # the compiled kernels take read-only inputs; the result's ``upper`` is
            out[key + "_array"] = arr
        out["_any_l"] = any(out["_l"])
        return out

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

    def run_in_boxes(self, problem: AllocationProblem, resolved: dict[str, Any], lower: np.ndarray,
                     upper: np.ndarray) -> BatchResult:
        """Solve row r within its own box ``lower[r] ≤ F ≤ upper[r]`` ((N, n) N each, inside the box of
        ``resolved``, :meth:`resolve`'s output) in one batch — for a strategy that declares
        :attr:`row_boxes`. The result's per-muscle bound codes and its ``lower``/``upper`` are those of
        ``resolved`` (the batch's shared box); forces, status, residual and certificate are the rows'
        own. Raises :class:`OptionError` (field ``options.lower``) on a row whose box is empty."""
        if not self.row_boxes:
            raise NotImplementedError(f"strategy {self.name!r} does not take one box per row")
        N, n = problem.torques.shape[0], problem.model.n_muscles
        lo = np.ascontiguousarray(np.broadcast_to(np.asarray(lower, dtype=float), (N, n)))
        hi = np.ascontiguousarray(np.broadcast_to(np.asarray(upper, dtype=float), (N, n)))
        bad = np.argwhere(~(lo <= hi))
        if bad.size:
            r, i = (int(x) for x in bad[0])
            raise OptionError(f"options.lower.{problem.model.muscles[i]}",
                              f"row {r}: lower bound {lo[r, i]:g} N exceeds upper bound {hi[r, i]:g} N")
        t0 = time.perf_counter()
        raw = self.solve(problem, {**resolved, "lower": lo, "upper": hi})
        return finalise(self, problem, resolved, raw, time.perf_counter() - t0)



def finalise(
    strategy: Strategy, problem: AllocationProblem, resolved: dict[str, Any], raw: RawSolution, elapsed: float
) -> BatchResult:
    """The :class:`BatchResult` of ``raw`` (:func:`._results.batch_result`, the one builder)."""
    return batch_result(strategy, problem.model, resolved, problem.G, problem.torques, problem.gazes, raw, elapsed)
