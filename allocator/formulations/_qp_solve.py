"""Solve a :class:`~._qp_problem.BoundedQP` with a named backend, re-solve the rows it did not certify
with the reference, and certify every answer (one certificate, :mod:`allocator._certify`).

Statuses per row: ``optimal`` (certified, torque within tolerance), ``unattainable`` (certified
lexicographic solution, residual above the tolerance), ``solver_error`` (nothing certified: the
forces are the reference's uncertified answer, or the lower bounds when it had none — always finite).
"""

from __future__ import annotations

import numpy as np

from .._certify import certify_rows
from ._qp_backends import DEFAULT_BACKEND, get_backend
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
        x, _, how = reference_row(qp, int(i))
        ok_x = np.all(np.isfinite(x))
        F = x if ok_x else qp.lower.copy()
        cert, att, ok = certify_rows(qp.G_row(int(i))[None], qp.T[i][None], F[None], qp.weights, qp.lower, qp.upper,
                                     qp.axis_weights, tt[i:i + 1], qp.tolerances.force_N)
        sol.forces[i], sol.certificate[i], sol.attainable[i], sol.solved[i] = F, cert[0], att[0], ok[0] and ok_x
        sol.backend[i] = f"reference:{how}" if be.name == DEFAULT_BACKEND else f"reference:{how} ({be.name} failed)"
    return sol


def statuses(sol: QPSolution) -> np.ndarray:
    """(N,) object array: optimal / unattainable / solver_error."""
    out = np.where(sol.attainable, "optimal", "unattainable").astype(object)
    out[~sol.solved] = "solver_error"
    return out
