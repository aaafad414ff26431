"""Nonnegative (bounded) minimum-effort QP.

    minimise Σ wᵢ Fᵢ²   subject to   G F = T,   lower ≤ F ≤ upper

G is λ-scaled, so F is in LR-equivalent newtons: the default bounds 0 … the model's reference maximum
force (:func:`allocator._bounds.default_upper`; the LR's 1.471 N in the bundled models) are 0–100 % activation for every muscle, and each tension λᵢFᵢ stays within that muscle's own
maximum force. A torque outside the attainable set is not an error: the solution is lexicographic —
first the least weighted torque error Σ aₖ (G F − T)ₖ² (``axis_weights`` a over x, y, z), then the least
effort among those — with status ``unattainable`` and a nonzero residual.

The problem is a :class:`~._qp_problem.BoundedQP`; it is solved by a named backend from the registry
(:mod:`._qp_backends`): ``dual_newton`` (default; the project's vectorised engine — dual semi-smooth
Newton with an exact active-set finish for attainable torques, facet enumeration of the attainable
zonotope for the others; ``active_set`` is accepted as its former name), or a third-party solver per
row: ``clarabel``, ``osqp``, ``daqp``, ``quadprog`` (through qpsolvers) and ``cvxpy`` (with Clarabel).
Every answer is certified by the one certificate (:mod:`allocator._certify`); rows a backend does not
certify are re-solved by the reference (:mod:`._qp_reference`), counted in ``n_reference``, and the
result's ``backend`` says which one answered each row.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._errors import OptionError
from .._bounds import UPPER_DEFAULT_DOC, upper_bounds
from .._model import EyeModel
from .._options import FORCE_LIMIT_N, PER_MUSCLE, WEIGHT_MAX, WEIGHT_MIN, OptionSpec, axis_vector, parse_float, per_muscle
from .._problem import AllocationProblem
from ._base import TOLERANCE_SPEC, FastAnswer, FastRequest, RawSolution, Strategy
from ._cost import FIXED_BYTES, FIXED_S, Cost
from ._one_row import qp_row
from ._qp_backends import ALIASES, DEFAULT_BACKEND, KNOWN_BACKENDS, available_backends, canonical_backend
from ._qp_problem import BoundedQP, Tolerances
from ._qp_solve import solve_problem, statuses

__all__ = ["NonnegativeQP", "bounds_options", "resolve_bounds", "bounded_qp"]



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


#: CPU per row at six muscles by backend, s (benchmarks/costs.py, rounded up; the qpsolvers backends and
#: cvxpy build one problem per row).
QP_ROW_S = {"dual_newton": 3e-5, "daqp": 1.5e-3, "quadprog": 1.5e-3, "cvxpy": 1e-2, "*": 3e-3}


class NonnegativeQP(Strategy):
    name = "nonnegative_qp"
    box_optimal = True  # the lexicographic bounded QP over lower ≤ F ≤ upper
    row_boxes = True  # the engine's BoundedQP takes (N, n) bounds (solve_qp_rows)
    sequence = "qp"  # the temporal problem is this QP plus ρ‖F − Fₜ₋₁‖²_W and each step's box
    description = (
        "Minimum effort Σ wᵢFᵢ² with G F = T and lower ≤ F ≤ upper; unattainable torques get the least "
        "torque error first, then the least effort (status 'unattainable')."
    )
    options_spec = bounds_options() + (
        OptionSpec("backend", "string", DEFAULT_BACKEND,
                   "Solver backend of the bounded QP (every known one; those installed here: allocator.backends(); "
                   "'active_set' is the default's former name).",
                   choices=KNOWN_BACKENDS + tuple(ALIASES), kind="choice"),
        TOLERANCE_SPEC,
    )

    @classmethod
    def installed_backends(cls) -> tuple[str, ...]:
        """Backends installed here (default first), then the accepted former names (:data:`._qp_backends.ALIASES`)."""
        return available_backends() + tuple(ALIASES)

    def resolve(self, model: EyeModel) -> dict[str, Any]:
        out = resolve_bounds(self, model)
        backend = canonical_backend(self.option("backend"))
        out["backend"] = backend
        return out

    def solve(self, problem: AllocationProblem, resolved: dict[str, Any]) -> RawSolution:
        return solve_qp_rows(problem.G, problem.torques, resolved, self.tolerance())

    def fast_path(self, request: FastRequest, scalars: dict[str, Any]) -> FastAnswer | None:
        """One attainable row with the default backend: the engine's compiled row kernel
        (:func:`._one_row.qp_row`), the very code the batched engine runs on that row. Declined:
        other backends, unattainable torques, rows the kernel hands back."""
        if scalars["backend"] != DEFAULT_BACKEND:
            return None
        out = qp_row(request, scalars, scalars["_tol"])
        if out is None:
            return None
        return FastAnswer(out[0], "optimal", DEFAULT_BACKEND, out[1])

    def cost(self, n_rows: int, n_muscles: int) -> Cost:
        """Per row: the engine's dual Newton on a 3-D dual, O(n) per iteration and up to ~n active-set
        changes, priced as (n/6)^2.5; the qpsolvers backends one call per row. Memory: the engine's
        (N, n) and (N, n, n) work arrays (benchmarks/costs.py: 11 µs and 2.9 KB per row at six
        muscles, 56 µs and 15 KB at twelve; the figures here err high)."""
        backend = self.options.get("backend", DEFAULT_BACKEND)
        backend = ALIASES.get(backend, backend) if isinstance(backend, str) else "*"
        per_row = QP_ROW_S.get(backend, QP_ROW_S["*"])
        growth = max(1.0, (n_muscles / 6.0) ** 2.5)
        return Cost(FIXED_S + n_rows * per_row * growth,
                    FIXED_BYTES + n_rows * (2000 + 120 * n_muscles * n_muscles))


def bounded_qp(G: np.ndarray, T: np.ndarray, resolved: dict[str, Any], tol: float) -> BoundedQP:
    """The typed problem of G (N|1, 3, n), T (N, 3) with the resolved options and the strategy's
    ``tolerance`` (both the torque and the force tolerance, as the option documents)."""
    return BoundedQP(G, T, resolved["weights"], resolved["lower"], resolved["upper"], resolved["axis_weights"],
                     Tolerances.from_strategy(tol))


def solve_qp_rows(G: np.ndarray, T: np.ndarray, resolved: dict[str, Any], tol: float) -> RawSolution:
    """Solve every row of the lexicographic bounded QP with the resolved options (shared with
    ``min_activation``). G (N|1, 3, n), T (N, 3)."""
    sol = solve_problem(bounded_qp(G, T, resolved, tol), resolved["backend"])
    return RawSolution(forces=sol.forces, status=statuses(sol), backend=sol.backend, certificate=sol.certificate,
                       n_reference=sol.n_reference)
