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
from .._result import BOUND_CODES, BatchResult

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


def _null_space_part(G: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(I − G⁺G) F for G (N or 1, 3, n), F (N, n)."""
    N, n = F.shape
    if G.shape[0] == 1:
        # One projector for every row (symmetric, so F Pᵀ = F P).
        P = np.eye(n) - np.linalg.pinv(G[0]) @ G[0]
        return F @ P
    return _row_diagnostics(G, F)[3].T.copy()


def _row_diagnostics(G: np.ndarray, F: np.ndarray):
    """Per-row-G diagnostics in the component-major layout: G as (3, n, N), F as (n, N), so every
    operation is a long contiguous pass (an (N, n) layout would run numpy's inner loops over the n ≈ 6
    muscles only).

    Returns produced torque (3, N) N·mm, column norms ‖gᵢ‖ (n, N) mm, (I − G⁺G) F as (n, N) N.
    G⁺G F = Gᵀ (GGᵀ)⁻¹ G F with the 3×3 GGᵀ inverted in closed form (adjugate / determinant) where
    it is well conditioned (relative determinant above 1e-6: the adjugate then loses < 1e-13
    relative); the SVD pseudo-inverse for the other rows."""
    Gt = G.transpose(1, 2, 0)
    if not Gt.flags.c_contiguous:
        Gt = np.ascontiguousarray(Gt)
    Gx, Gy, Gz = Gt
    Ft = np.ascontiguousarray(F.T)
    dot = lambda a, b: np.einsum("kN,kN->N", a, b)  # noqa: E731
    px, py, pz = dot(Gx, Ft), dot(Gy, Ft), dot(Gz, Ft)
    col_norm = np.sqrt(Gx * Gx + Gy * Gy + Gz * Gz)
    a, b, c, d, e, f = dot(Gx, Gx), dot(Gx, Gy), dot(Gx, Gz), dot(Gy, Gy), dot(Gy, Gz), dot(Gz, Gz)
    c00, c01, c02 = d * f - e * e, c * e - b * f, b * e - c * d
    c11, c12, c22 = a * f - c * c, b * c - a * e, a * d - b * b
    det = a * c00 + b * c01 + c * c02
    t3 = (a + d + f) / 3.0
    ok = det > 1e-6 * np.where(t3 > 0, t3, 1.0) ** 3
    inv = 1.0 / np.where(ok, det, 1.0)
    null = Ft - Gx * ((c00 * px + c01 * py + c02 * pz) * inv)
    null -= Gy * ((c01 * px + c11 * py + c12 * pz) * inv)
    null -= Gz * ((c02 * px + c12 * py + c22 * pz) * inv)
    bad = np.flatnonzero(~ok)
    if bad.size:
        GF = np.stack([px[bad], py[bad], pz[bad]], axis=1)
        null[:, bad] = (F[bad] - np.einsum("Nki,Ni->Nk", np.linalg.pinv(G[bad]), GF)).T
    return np.stack([px, py, pz]), col_norm, Ft, null


def _bound_codes(lower: np.ndarray, upper: np.ndarray, tol: float, Ft: np.ndarray) -> np.ndarray:
    """(N, n) int8 indices into BOUND_CODES from the forces' (n, N) transpose ``Ft`` (the comparisons
    run as long contiguous passes; no per-element Python work)."""
    lo, hi = np.asarray(lower, dtype=float)[:, None], np.asarray(upper, dtype=float)[:, None]
    # The last matching rule wins: at lower (1), at upper (2), below lower (3), above upper (4).
    # Applied in that order with np.where (boolean-mask assignments are several times slower).
    dl, du = Ft - lo, Ft - hi
    code = np.where(np.abs(du) <= tol, np.int8(2), (np.abs(dl) <= tol).view(np.int8))
    code = np.where(Ft < lo - tol, np.int8(3), code)
    code = np.where(Ft > hi + tol, np.int8(4), code)
    return np.ascontiguousarray(code.T)


def _bound_labels(F: np.ndarray, lower: np.ndarray, upper: np.ndarray, tol: float) -> np.ndarray:
    """(N, n) object array of BOUND_CODES."""
    return _BOUND_OBJECTS[_bound_codes(lower, upper, tol, np.ascontiguousarray(F.T))]


_BOUND_OBJECTS = np.array(BOUND_CODES, dtype=object)


def finalise(
    strategy: Strategy, problem: AllocationProblem, resolved: dict[str, Any], raw: RawSolution, elapsed: float
) -> BatchResult:
    model = problem.model
    G = problem.G
    F = np.ascontiguousarray(raw.forces, dtype=float)
    tol = strategy.tolerance()
    lower, upper, w = resolved["lower"], resolved["upper"], resolved["weights"]
    # Every per-muscle diagnostic runs on the (n, N) transpose: long contiguous passes, and einsum
    # rather than BLAS for the skinny products (a multi-threaded BLAS on (6, N) operands competes
    # with itself on a busy machine).
    if G.shape[0] == 1:
        G0 = G[0]
        Ft = np.ascontiguousarray(F.T)
        produced_t = np.einsum("ak,kN->aN", G0, Ft)
        col_norm = np.sqrt(np.einsum("ak,ak->k", G0, G0))
        gross = np.einsum("k,kN->N", col_norm, np.abs(Ft))
        P = np.eye(F.shape[1]) - np.linalg.pinv(G0) @ G0  # one null-space projector for every row
        null_t = np.einsum("kj,jN->kN", P, Ft)
    else:
        produced_t, col_norm, Ft, null_t = _row_diagnostics(G, F)
        gross = np.einsum("kN,kN->N", np.abs(Ft), col_norm)
    produced = np.ascontiguousarray(produced_t.T)
    null = np.ascontiguousarray(null_t.T)
    residual = problem.torques - produced
    co = np.maximum(gross - np.sqrt(np.einsum("aN,aN->N", produced_t, produced_t)), 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        co_idx = np.where(gross > 0, co / np.where(gross > 0, gross, 1.0), 0.0)
    bound = _bound_codes(lower, upper, tol, Ft)
    lam_t = np.asarray(model.lam, dtype=float)[:, None]
    return BatchResult(
        muscles=model.muscles,
        forces=F,
        tensions=np.ascontiguousarray((Ft * lam_t).T),
        torque=problem.torques,
        produced_torque=produced,
        residual=residual,
        residual_norm=np.sqrt(np.einsum("Ni,Ni->N", residual, residual)),
        status=np.asarray(raw.status, dtype=object),
        active=F > tol,
        bound_code=bound,
        negative=F < -tol,
        null_space_forces=null,
        internal_load=np.sqrt(np.einsum("kN,kN->N", null_t, null_t)),
        co_contraction=co,
        co_contraction_index=co_idx,
        objective=np.einsum("k,kN,kN->N", np.asarray(w, dtype=float), Ft, Ft),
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
