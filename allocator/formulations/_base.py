"""The strategy interface. Strategies hold options only; building the problem and the diagnostics
shared by every strategy live here."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._errors import OptionError
from .._model import EyeModel
from .._options import OptionSpec, parse_float
from .._problem import AllocationProblem
from .._result import BOUND_CODES, BatchResult

__all__ = ["Strategy", "RawSolution", "TOLERANCE_SPEC", "torque_scale"]

TOLERANCE_SPEC = OptionSpec(
    "tolerance",
    "float",
    1e-9,
    "Force threshold for counting a muscle active (F > tolerance) or at a bound, and the relative "
    "torque tolerance: a residual above tolerance × (1 + ‖T‖) makes a torque unattainable.",
    unit="N",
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
        known = {s.name for s in self.options_spec}
        for k in options:
            if k not in known:
                raise OptionError(f"options.{k}", f"is not an option of strategy {self.name!r}", choices=sorted(known))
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


def _null_space_part(G: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(I − G⁺G) F for G (N or 1, 3, n), F (N, n)."""
    N, n = F.shape
    if G.shape[0] == 1:
        # One projector for every row (symmetric, so F Pᵀ = F P).
        P = np.eye(n) - np.linalg.pinv(G[0]) @ G[0]
        return F @ P
    # Per-row G: G⁺G = Gᵀ(GGᵀ)⁻¹G where GGᵀ is well conditioned (a determinant test against the
    # trace scale is enough to pick those rows); the SVD pseudo-inverse for the rest.
    GGt = np.einsum("Nik,Njk->Nij", G, G)
    scale = (np.trace(GGt, axis1=1, axis2=2) / 3.0) ** 3
    ok = np.linalg.det(GGt) > 1e-12 * np.where(scale > 0, scale, 1.0)
    GF = np.einsum("Nik,Nk->Ni", G, F)
    out = np.empty_like(F)
    idx = np.flatnonzero(ok)
    if idx.size:
        y = np.linalg.solve(GGt[idx], GF[idx][..., None])[..., 0]
        out[idx] = F[idx] - np.einsum("Nik,Ni->Nk", G[idx], y)
    idx = np.flatnonzero(~ok)
    if idx.size:
        out[idx] = F[idx] - np.einsum("Nki,Ni->Nk", np.linalg.pinv(G[idx]), GF[idx])
    return out


def _bound_labels(F: np.ndarray, lower: np.ndarray, upper: np.ndarray, tol: float) -> np.ndarray:
    """(N, n) object array of BOUND_CODES, built from integer codes (no per-element Python work)."""
    code = np.zeros(F.shape, dtype=np.int8)  # free
    code[np.abs(F - lower) <= tol] = 1
    code[np.abs(F - upper) <= tol] = 2
    code[F < lower - tol] = 3
    code[F > upper + tol] = 4
    return _BOUND_OBJECTS[code]


_BOUND_OBJECTS = np.array(BOUND_CODES, dtype=object)


def finalise(
    strategy: Strategy, problem: AllocationProblem, resolved: dict[str, Any], raw: RawSolution, elapsed: float
) -> BatchResult:
    model = problem.model
    G = problem.G
    F = np.ascontiguousarray(raw.forces, dtype=float)
    tol = strategy.tolerance()
    lower, upper, w = resolved["lower"], resolved["upper"], resolved["weights"]
    produced = np.einsum("Nik,Nk->Ni", np.broadcast_to(G, (F.shape[0],) + G.shape[1:]), F)
    residual = problem.torques - produced
    col_norm = np.linalg.norm(G, axis=1)  # (N or 1, n)
    absF = np.abs(F)
    gross = np.sum(absF * col_norm, axis=1)
    co = np.maximum(gross - np.linalg.norm(produced, axis=1), 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        co_idx = np.where(gross > 0, co / np.where(gross > 0, gross, 1.0), 0.0)
    null = _null_space_part(G, F)
    bound = _bound_labels(F, lower, upper, tol)
    return BatchResult(
        muscles=model.muscles,
        forces=F,
        tensions=F * model.lam[None, :],
        torque=problem.torques,
        produced_torque=produced,
        residual=residual,
        residual_norm=np.linalg.norm(residual, axis=1),
        status=np.asarray(raw.status, dtype=object),
        active=F > tol,
        bound=bound,
        negative=F < -tol,
        null_space_forces=null,
        internal_load=np.linalg.norm(null, axis=1),
        co_contraction=co,
        co_contraction_index=co_idx,
        objective=np.sum(w[None, :] * F * F, axis=1),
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
    )
