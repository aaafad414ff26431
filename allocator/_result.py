"""Allocation results. Diagnostics are computed once, here, from the forces a strategy returned.

Definitions (all in the head frame of docs/model-and-frame.md):

* ``forces`` F (N): the paper's activation-force vector, in LR-equivalent newtons (G is λ-scaled).
* ``tensions`` λᵢFᵢ (N): the pull of each muscle on the globe.
* ``produced_torque`` G F and ``residual`` = requested − produced (N·mm).
* ``null_space_forces`` (I − G⁺G) F (N): the part of F that produces no torque (the paper's
  homogeneous solution); ``internal_load`` is its Euclidean norm (N).
* ``co_contraction`` Σᵢ |Fᵢ| ‖gᵢ‖ − ‖G F‖ (N·mm): the torque that the muscles spend fighting each
  other (zero when every active muscle pulls the same way); ``co_contraction_index`` is that divided by
  Σᵢ |Fᵢ| ‖gᵢ‖ (0 = no antagonism, → 1 = almost all torque cancels).
* ``bound`` per muscle: ``lower`` / ``upper`` (within ``tolerance`` of the bound), ``free``, or
  ``below_lower`` / ``above_upper`` when a strategy without bounds (pseudo-inverse) leaves them.
* ``upper`` (N) the upper bounds used and ``upper_source`` where they came from: the model's reference
  muscle's maximum force (:attr:`allocator.EyeModel.reference_max_force`) unless ``options.upper``.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

__all__ = ["AllocationResult", "BatchResult", "STATUSES", "BOUND_CODES"]

#: Result statuses. ``optimal``: the torque is produced exactly and every condition of the strategy
#: holds; ``unattainable``: no admissible forces produce the torque, the residual says by how much;
#: ``negative_tension``: the strategy's forces include a negative (pushing) muscle force, reported
#: as computed, never clipped; ``above_maximum``: a force exceeds its upper bound (strategies without
#: bounds); ``solver_error``: no backend produced a certified answer.
STATUSES = ("optimal", "unattainable", "negative_tension", "above_maximum", "solver_error")
BOUND_CODES = ("free", "lower", "upper", "below_lower", "above_upper")
_BOUND_OBJECTS = np.array(BOUND_CODES, dtype=object)


def _ro(a: Any) -> Any:
    if isinstance(a, np.ndarray):
        a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Results of N requests as arrays (leading axis N, muscle axis in :attr:`muscles` order)."""

    muscles: tuple[str, ...]
    forces: np.ndarray  # (N, n) N
    tensions: np.ndarray  # (N, n) N
    torque: np.ndarray  # (N, 3) N·mm
    produced_torque: np.ndarray  # (N, 3) N·mm
    residual: np.ndarray  # (N, 3) N·mm
    residual_norm: np.ndarray  # (N,) N·mm
    status: np.ndarray  # (N,) str
    active: np.ndarray  # (N, n) bool
    bound_code: np.ndarray  # (N, n) int8 index into BOUND_CODES (``bound`` gives the labels)
    negative: np.ndarray  # (N, n) bool
    null_space_forces: np.ndarray  # (N, n) N
    internal_load: np.ndarray  # (N,) N
    co_contraction: np.ndarray  # (N,) N·mm
    co_contraction_index: np.ndarray  # (N,)
    objective: np.ndarray  # (N,) N² (Σ wᵢ Fᵢ²)
    certificate: np.ndarray  # (N,) N·mm, largest optimality-condition violation found (NaN: not checked)
    backend: np.ndarray  # (N,) str
    strategy: str
    options: dict[str, Any]
    model: str
    eye: str
    wrap: str
    gazes: Sequence[dict[str, Any] | None] | None  # per row, or one for all
    lower: np.ndarray  # (n,) N
    upper: np.ndarray  # (n,) N
    tolerance: float
    solve_time_s: float
    n_reference: int = 0
    switched_off: np.ndarray | None = None  # (N, n) bool
    minimal_sets: list[list[tuple[str, ...]]] | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    upper_source: str = ""  # where ``upper`` came from (model reference force or options.upper)

    def __post_init__(self) -> None:
        for v in self.__dict__.values():
            _ro(v)

    def __len__(self) -> int:
        return int(self.forces.shape[0])

    def __str__(self) -> str:
        """A short summary: rows, statuses, the strategy and model, the largest residual (N·mm) and the
        mean tension per muscle (N)."""
        N = len(self)
        counts = ", ".join(f"{k} {v}" for k, v in self.status_counts().items())
        lines = [f"{N} allocations · {self.strategy} · model {self.model}, {self.eye} eye · {counts or 'no rows'}"]
        if N:
            width = max(len(m) for m in self.muscles)
            lines.append(f"largest residual {float(self.residual_norm.max()):.3g} N·mm · "
                         f"solve {self.solve_time_s:.3g} s")
            lines.append("tensions (N), mean [min … max]:")
            lines += [f"  {m:<{width}}  {mean:9.6f}  [{lo:.6f} … {hi:.6f}]" for m, mean, lo, hi in zip(
                self.muscles, self.tensions.mean(axis=0).tolist(), self.tensions.min(axis=0).tolist(),
                self.tensions.max(axis=0).tolist())]
        return "\n".join(lines)

    def __repr__(self) -> str:
        return (f"BatchResult(rows={len(self)}, strategy={self.strategy!r}, model={self.model!r}, eye={self.eye!r}, "
                f"status={self.status_counts()!r}, muscles={self.muscles!r})")

    @cached_property
    def bound(self) -> np.ndarray:
        """(N, n) object array of :data:`BOUND_CODES` labels per row and muscle, built from
        :attr:`bound_code` on first access (the codes are what the batch computes)."""
        out = _BOUND_OBJECTS[self.bound_code]
        out.setflags(write=False)
        return out

    def status_counts(self) -> dict[str, int]:
        return dict(Counter(self.status.tolist()))

    def row(self, i: int) -> AllocationResult:
        """Request i as an :class:`AllocationResult` (``solve_time_s`` is the batch time / N)."""
        n = len(self)
        if not -n <= i < n:
            raise IndexError(f"row {i} out of range for {n} results")
        names = self.muscles
        pick = lambda mask: tuple(m for m, b in zip(names, mask) if b)  # noqa: E731
        return AllocationResult(
            muscles=names,
            forces=self.forces[i].copy(),
            tensions=self.tensions[i].copy(),
            torque=self.torque[i].copy(),
            produced_torque=self.produced_torque[i].copy(),
            residual=self.residual[i].copy(),
            residual_norm=float(self.residual_norm[i]),
            status=str(self.status[i]),
            active=pick(self.active[i]),
            negative=pick(self.negative[i]),
            bound=dict(zip(names, (BOUND_CODES[c] for c in self.bound_code[i].tolist()))),
            null_space_forces=self.null_space_forces[i].copy(),
            internal_load=float(self.internal_load[i]),
            co_contraction=float(self.co_contraction[i]),
            co_contraction_index=float(self.co_contraction_index[i]),
            objective=float(self.objective[i]),
            certificate=float(self.certificate[i]),
            backend=str(self.backend[i]),
            strategy=self.strategy,
            options=dict(self.options),
            model=self.model,
            eye=self.eye,
            wrap=self.wrap,
            gaze=None if self.gazes is None else self.gazes[i if len(self.gazes) > 1 else 0],
            tolerance=self.tolerance,
            solve_time_s=self.solve_time_s / max(n, 1),
            switched_off=() if self.switched_off is None else pick(self.switched_off[i]),
            minimal_sets=None if self.minimal_sets is None else list(self.minimal_sets[i]),
            upper=self.upper.copy(),
            upper_source=self.upper_source,
        )

    def to_dict(self) -> dict[str, Any]:
        """Compact JSON-ready arrays; muscle axes follow ``muscles``."""
        d: dict[str, Any] = {
            "muscles": list(self.muscles),
            "strategy": self.strategy,
            "options": _jsonable(self.options),
            "model": self.model,
            "eye": self.eye,
            "wrap": self.wrap,
            "forces": self.forces.tolist(),
            "tensions": self.tensions.tolist(),
            "torque": self.torque.tolist(),
            "produced_torque": self.produced_torque.tolist(),
            "residual_torque": self.residual.tolist(),
            "residual_norm": self.residual_norm.tolist(),
            "status": self.status.tolist(),
            "active_count": self.active.sum(axis=1).tolist(),
            "internal_load": self.internal_load.tolist(),
            "co_contraction": self.co_contraction.tolist(),
            "objective": self.objective.tolist(),
            "backend": self.backend.tolist(),
            "upper": self.upper.tolist(),
            "upper_source": self.upper_source,
            "n_reference": self.n_reference,
            "solve_time_s": self.solve_time_s,
        }
        return d


@dataclass(frozen=True, eq=False)
class AllocationResult:
    """One allocation. Arrays follow :attr:`muscles`; the ``*_by_muscle`` properties key them by name.

    Units: forces/tensions N; torques N·mm in the head frame (x elevation, y extorsion, z adduction for a
    right eye); ``solve_time_s`` s. See the module docstring for the diagnostic definitions.
    """

    muscles: tuple[str, ...]
    forces: np.ndarray
    tensions: np.ndarray
    torque: np.ndarray
    produced_torque: np.ndarray
    residual: np.ndarray
    residual_norm: float
    status: str
    active: tuple[str, ...]
    negative: tuple[str, ...]
    bound: dict[str, str]
    null_space_forces: np.ndarray
    internal_load: float
    co_contraction: float
    co_contraction_index: float
    objective: float
    certificate: float
    backend: str
    strategy: str
    options: dict[str, Any]
    model: str
    eye: str
    wrap: str
    gaze: dict[str, Any] | None
    tolerance: float
    solve_time_s: float
    switched_off: tuple[str, ...] = ()
    minimal_sets: list[tuple[str, ...]] | None = None
    upper: np.ndarray | None = None  # (n,) N, the upper bounds used
    upper_source: str = ""  # where ``upper`` came from (model reference force or options.upper)

    def __post_init__(self) -> None:
        for v in self.__dict__.values():
            if type(v) is np.ndarray:
                v.setflags(write=False)

    @classmethod
    def _trusted(cls, **fields: Any) -> AllocationResult:
        """Build from a complete set of fields whose arrays are already read-only, without the
        dataclass ``__init__`` (29 frozen-attribute writes: a third of a fast-path call)."""
        if fields.keys() != _ALLOCATION_FIELDS:
            raise TypeError(f"fields differ from AllocationResult's: {sorted(_ALLOCATION_FIELDS ^ fields.keys())}")
        obj = object.__new__(cls)
        obj.__dict__.update(fields)
        return obj

    def __str__(self) -> str:
        """A short summary with units: status, tensions by muscle (N), residual (N·mm), active set."""
        t = ", ".join(f"{v:g}" for v in self.torque.tolist())
        width = max(len(m) for m in self.muscles) if self.muscles else 0
        lines = [f"{self.status}: torque [{t}] N·mm at {_gaze_text(self.gaze)} · {self.strategy} ({self.backend}) · "
                 f"model {self.model}, {self.eye} eye",
                 "tensions (N):"]
        lines += [f"  {m:<{width}}  {v:9.6f}" for m, v in zip(self.muscles, self.tensions.tolist())]
        # Round-off (1e-15 N·mm) is shown as such, not as digits that differ between machines.
        res = f"{self.residual_norm:.3g}" if self.residual_norm >= 1e-12 else "< 1e-12"
        lines.append(f"residual {res} N·mm · active {', '.join(self.active) or 'none'}")
        if self.negative:
            lines.append(f"negative (pushing) forces: {', '.join(self.negative)}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        tensions = ", ".join(f"{m!r}: {v:.6g}" for m, v in zip(self.muscles, self.tensions.tolist()))
        return (f"AllocationResult(status={self.status!r}, strategy={self.strategy!r}, model={self.model!r}, "
                f"eye={self.eye!r}, torque_Nmm={self.torque.tolist()!r}, gaze={self.gaze!r}, "
                f"tensions_N={{{tensions}}}, residual_norm_Nmm={self.residual_norm:.3g}, active={self.active!r}, "
                f"backend={self.backend!r})")

    @property
    def forces_by_muscle(self) -> dict[str, float]:
        return dict(zip(self.muscles, self.forces.tolist()))

    @property
    def tensions_by_muscle(self) -> dict[str, float]:
        return dict(zip(self.muscles, self.tensions.tolist()))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary; per-muscle quantities keyed by muscle name."""
        d = {
            "muscles": list(self.muscles),
            "forces": self.forces_by_muscle,
            "tensions": self.tensions_by_muscle,
            "torque": self.torque.tolist(),
            "produced_torque": self.produced_torque.tolist(),
            "residual_torque": self.residual.tolist(),
            "residual_norm": self.residual_norm,
            "status": self.status,
            "active": list(self.active),
            "negative": list(self.negative),
            "bound": dict(self.bound),
            "null_space_forces": dict(zip(self.muscles, self.null_space_forces.tolist())),
            "internal_load": self.internal_load,
            "co_contraction": self.co_contraction,
            "co_contraction_index": self.co_contraction_index,
            "objective": self.objective,
            "certificate": None if np.isnan(self.certificate) else self.certificate,
            "backend": self.backend,
            "strategy": self.strategy,
            "options": _jsonable(self.options),
            "model": self.model,
            "eye": self.eye,
            "wrap": self.wrap,
            "gaze": self.gaze,
            "tolerance": self.tolerance,
            "solve_time_s": self.solve_time_s,
            "switched_off": list(self.switched_off),
            "upper": None if self.upper is None else dict(zip(self.muscles, self.upper.tolist())),
            "upper_source": self.upper_source,
        }
        if self.minimal_sets is not None:
            d["minimal_sets"] = [list(s) for s in self.minimal_sets]
        return d


_ALLOCATION_FIELDS = frozenset(AllocationResult.__dataclass_fields__)


def _gaze_text(gaze: dict[str, Any] | None) -> str:
    if gaze is None:
        return "primary position"
    if "horizontal_deg" in gaze:
        return f"gaze {gaze['horizontal_deg']:g}° horizontal, {gaze['vertical_deg']:g}° vertical"
    if "rotation_vector_deg" in gaze:
        return f"rotation vector {list(gaze['rotation_vector_deg'])}°"
    return "a given rotation matrix"


def _jsonable(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.generic):
        return v.item()
    return v
