"""Nonnegative (bounded) minimum-effort QP.

    minimise Σ wᵢ Fᵢ²   subject to   G F = T,   lower ≤ F ≤ upper

G is λ-scaled, so F is in LR-equivalent newtons: the default bounds 0 … the model's reference maximum
force (:func:`allocator._bounds.default_upper`; the LR's 1.471 N in the bundled models) are 0–100 % activation for every muscle, and each tension λᵢFᵢ stays within that muscle's own
maximum force. A torque outside the attainable set is not an error: the solution is lexicographic —
first the least weighted torque error Σ aₖ (G F − T)ₖ² (``axis_weights`` a over x, y, z), then the least
effort among those — with status ``unattainable`` and a nonzero residual.

Backends: ``active_set`` (default; the project's vectorised exact engine, see ``_qp_engine``: dual
semi-smooth Newton for attainable torques, facet enumeration of the attainable zonotope for the
others, every row certified; rows it does not certify are re-solved by the reference in
``_qp_reference`` and counted in ``n_reference``), or a third-party
solver per row: ``clarabel``, ``osqp``, ``daqp``, ``quadprog`` (through qpsolvers) and ``cvxpy`` (with
Clarabel). A third-party answer that fails certification falls back to the reference; the result's
``backend`` says which one answered each row.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._errors import OptionError, UnknownBackendError
from .._bounds import UPPER_DEFAULT_DOC, upper_bounds
from .._model import EyeModel
from .._options import FORCE_LIMIT_N, PER_MUSCLE, WEIGHT_MAX, WEIGHT_MIN, OptionSpec, axis_vector, parse_float, per_muscle
from .._problem import AllocationProblem
from .._certify import kkt_violation
from ._base import TOLERANCE_SPEC, RawSolution, Strategy
from ._qp_backends import ALL_BACKENDS, available_backends, solve_row_with
from ._qp_engine import CERTIFY_TOL, solve_exact
from ._qp_reference import lexicographic_row

__all__ = ["NonnegativeQP", "bounds_options", "resolve_bounds"]

# CERTIFY_TOL (imported from the engine): relative KKT violation above which a row is not certified.


def bounds_options() -> tuple[OptionSpec, ...]:
    return (
        OptionSpec("lower", PER_MUSCLE, 0.0, "Lower force bound per muscle (≥ 0: muscles only pull).", "N",
                   kind="per_muscle", ge=0.0, le=FORCE_LIMIT_N),
        OptionSpec("upper", PER_MUSCLE, None,
                   f"Upper force bound per muscle, LR-equivalent ({UPPER_DEFAULT_DOC}).",
                   "N", kind="per_muscle", ge=0.0, le=FORCE_LIMIT_N, nullable=True),
        OptionSpec("weights", PER_MUSCLE, 1.0, "Effort weights wᵢ in Σ wᵢFᵢ².", "1/N²",
                   kind="per_muscle", ge=WEIGHT_MIN, le=WEIGHT_MAX),
        OptionSpec("axis_weights", "number | {x, y, z} | [x, y, z]", 1.0,
                   "Weights aₖ of the torque error Σ aₖ(GF − T)ₖ² (head-frame axes) minimised first when T is "
                   "unattainable.", "1/(N·mm)²", kind="axes", ge=WEIGHT_MIN, le=WEIGHT_MAX),
    )


def resolve_bounds(strategy: Strategy, model: EyeModel) -> dict[str, Any]:
    nonneg = lambda f, v: parse_float(f, v, minimum=0.0)  # noqa: E731
    pos = lambda f, v: parse_float(f, v, minimum=0.0, strict=True)  # noqa: E731
    lower = per_muscle("options.lower", strategy.option("lower"), model, 0.0, nonneg)
    upper = upper_bounds("options.upper", strategy.option("upper"), model)
    bad = np.flatnonzero(lower > upper)
    if bad.size:
        m = model.muscles[bad[0]]
        raise OptionError(f"options.lower.{m}", f"lower bound {lower[bad[0]]:g} N exceeds upper bound {upper[bad[0]]:g} N")
    return {
        "lower": lower,
        "upper": upper,
        "weights": per_muscle("options.weights", strategy.option("weights"), model, 1.0, pos),
        "axis_weights": axis_vector("options.axis_weights", strategy.option("axis_weights")),
    }


class NonnegativeQP(Strategy):
    name = "nonnegative_qp"
    description = (
        "Minimum effort Σ wᵢFᵢ² with G F = T and lower ≤ F ≤ upper; unattainable torques get the least "
        "torque error first, then the least effort (status 'unattainable')."
    )
    options_spec = bounds_options() + (
        OptionSpec("backend", "string", "active_set",
                   "QP solver backend (every known one; those installed here: allocator.backends()).",
                   choices=ALL_BACKENDS, kind="choice"),
        TOLERANCE_SPEC,
    )

    def resolve(self, model: EyeModel) -> dict[str, Any]:
        out = resolve_bounds(self, model)
        backend = self.option("backend")
        if backend not in ALL_BACKENDS:
            raise UnknownBackendError("options.backend", f"unknown backend {backend!r}", choices=available_backends())
        if backend not in available_backends():
            raise UnknownBackendError("options.backend", f"backend {backend!r} is not installed", choices=available_backends())
        out["backend"] = backend
        return out

    def solve(self, problem: AllocationProblem, resolved: dict[str, Any]) -> RawSolution:
        return solve_qp_rows(problem.G, problem.torques, resolved, self.tolerance())


def filled(N: int, value: str) -> np.ndarray:
    """(N,) object array of one string (``np.full`` with dtype=object is ~50× slower than fill)."""
    out = np.empty(N, dtype=object)
    out.fill(value)
    return out


def solve_qp_rows(G: np.ndarray, T: np.ndarray, resolved: dict[str, Any], tol: float) -> RawSolution:
    """Solve every row of the lexicographic bounded QP with the resolved options (shared with
    ``min_activation``). G (N|1, 3, n), T (N, 3)."""
    N, n = T.shape[0], G.shape[2]
    w, l, u, a = resolved["weights"], resolved["lower"], resolved["upper"], resolved["axis_weights"]
    backend = resolved["backend"]
    scale = 1.0 + np.sqrt(np.einsum("Ni,Ni->N", T, T))  # torque_scale: 1 + ‖T‖ (N·mm)
    tol_abs = tol * scale
    status = filled(N, "optimal")
    labels = filled(N, backend)
    if backend == "active_set":
        eng = solve_exact(G, T, w, l, u, a, tol_abs, tol=tol)
        F, cert, todo = eng.forces, eng.certificate, ~eng.solved
        status[~eng.attainable] = "unattainable"
    else:
        F = np.zeros((N, n))
        cert = np.full(N, np.nan)
        todo = np.ones(N, dtype=bool)
        row = solve_row_with(backend)
        for i in range(N):
            Gi = G[0] if G.shape[0] == 1 else G[i]
            x, att = row(Gi, T[i], w, l, u, a, tol_abs[i])
            if x is None:
                continue
            c = kkt_violation(Gi, T[i], x, w, l, u, a, attainable=att, tol=max(tol, 1e-9))
            if c <= CERTIFY_TOL * 10:
                F[i], cert[i], todo[i] = x, c, False
                status[i] = "optimal" if att else "unattainable"
    n_ref = int(todo.sum())
    for i in np.flatnonzero(todo):
        Gi = G[0] if G.shape[0] == 1 else G[i]
        x, att, how = lexicographic_row(Gi, T[i], w, l, u, a, tol_abs[i])
        c = kkt_violation(Gi, T[i], x, w, l, u, a, attainable=att, tol=max(tol, 1e-9))
        F[i], cert[i] = x, c
        labels[i] = f"reference:{how}" if backend == "active_set" else f"reference:{how} ({backend} failed)"
        status[i] = ("optimal" if att else "unattainable") if c <= CERTIFY_TOL else "solver_error"
    return RawSolution(forces=F, status=status, backend=labels, certificate=cert, n_reference=n_ref)
