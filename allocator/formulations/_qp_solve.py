"""Solve a :class:`~._qp_problem.BoundedQP` with a named backend, re-solve the rows it did not certify
with the reference, and certify every answer (one certificate, :mod:`allocator._certify`).

Statuses per row: ``optimal`` (certified, torque within tolerance), ``unattainable`` (certified
lexicographic solution, residual above the tolerance), ``solver_error`` (nothing certified: the
forces are the reference's uncertified answer, or the lower bounds when it had none — always finite).

The Clarabel second opinion (the same two-phase solve by an interior-point method) is tried only on a
row the reference did not certify: BVLS works on √a-scaled rows and loses digits when the axis
weights span many decades (``tests/allocator/formulations/test_numerics.py``: 12 decades). Measured:
0 rows on every seeded set of ``benchmarks/qp_sets.py`` (docs/numerics.md, "Tiers").
"""

from __future__ import annotations

import numpy as np

from .._certify import certify_rows
from ._qp_backends import DEFAULT_BACKEND, available_backends, get_backend, solve_row_with
from ._qp_problem import BoundedQP, QPSolution
from ._qp_reference import reference_row

__all__ = ["solve_problem", "statuses"]


def solve_problem(qp: BoundedQP, backend: str = DEFAULT_BACKEND) -> QPSolution:
    """Every row of ``qp`` by ``backend`` (a registered name or alias), the reference for the rest."""
    be = get_backend(backend)
    sol = be.solve(qp)
    todo = np.flatnonzero(~sol.solved)
    sol.n_reference += int(todo.size)
    tt = qp.torque_tol
    for i in todo:
        i = int(i)
        x, _, how = reference_row(qp, i)
        F, cert, att, ok = _certified(qp, i, x)
        if not ok and _SECOND in available_backends() and be.name != _SECOND:
            # BVLS loses accuracy when the axis weights span many decades (its rows are scaled by √a);
            # an interior-point solve of the same two phases is the second opinion.
            x2, _ = solve_row_with(_SECOND)(qp.G_row(i), qp.T[i], qp.weights, qp.lower_row(i), qp.upper_row(i),
                                            qp.axis_weights, float(tt[i]),
                                            None if qp.linear is None else qp.linear_row(i))
            if x2 is not None:
                F2, cert2, att2, ok2 = _certified(qp, i, x2)
                if ok2 or cert2 < cert:
                    F, cert, att, ok, how = F2, cert2, att2, ok2, _SECOND
        sol.forces[i], sol.certificate[i], sol.attainable[i], sol.solved[i] = F, cert, att, ok
        sol.backend[i] = f"reference:{how}" if be.name == DEFAULT_BACKEND else f"reference:{how} ({be.name} failed)"
    return sol


_SECOND = "clarabel"


def _certified(qp: BoundedQP, i: int, x: np.ndarray) -> tuple[np.ndarray, float, bool, bool]:
    """(forces, certificate, attainable, certified) of answer x to row i; non-finite → the lower bounds."""
    finite = bool(np.all(np.isfinite(x)))
    F = x if finite else qp.lower_row(i).copy()
    cert, att, ok = certify_rows(qp.G_row(i)[None], qp.T[i][None], F[None], qp.weights, qp.lower_row(i),
                                 qp.upper_row(i), qp.axis_weights, qp.torque_tol[i:i + 1], qp.tolerances.force_N,
                                 linear=None if qp.linear is None else qp.linear_row(i))
    return F, float(cert[0]), bool(att[0]), bool(ok[0]) and finite


def statuses(sol: QPSolution) -> np.ndarray:
    """(N,) object array: optimal / unattainable / solver_error."""
    out = np.empty(sol.attainable.shape, dtype=object)
    out.fill("optimal")  # one pointer copied per row; the (rare) others by index
    out[np.flatnonzero(~sol.attainable)] = "unattainable"
    out[np.flatnonzero(~sol.solved)] = "solver_error"
    return out
