"""The reference solver for one row of the bounded QP: exact active-set methods behind the shared
two-phase driver (:mod:`._qp_two_phase`). It answers the rows a backend did not certify.

* least residual (phase 1): ``min Σₖ aₖ (G F − T)ₖ²  s.t.  l ≤ F ≤ u`` by bounded-variable least squares
  (scipy's BVLS, an exact active-set method) on √a-scaled rows;
* least effort: the dual active-set QP ``daqp`` (primal tolerance 1e-12: its default 1e-6 would let
  bounds be violated by that much), Clarabel if daqp gives no answer.

Why a second implementation beside the compiled kernel (:mod:`._qp_kernel`, the one production
solve): it is the independent solve the certificate and the tests compare with
(``tests/allocator/formulations/test_engine_agreement.py``), and it answers what the kernel hands back.
Counted by ``python -m benchmarks.qp_tiers`` (docs/numerics.md, "Tiers"; 2000 rows per seeded set):
0 rows on the attainable, unattainable, per-row-gaze, pinned, left-eye, 12-muscle and
per-row-bounds-with-linear-term sets; 134 rows with a parallel seventh column and 264 with coplanar
columns — unattainable torques whose geometry is not in general position, where facet enumeration
does not apply.
"""

from __future__ import annotations

import warnings

import numpy as np

from ._qp_problem import BoundedQP
from ._qp_two_phase import two_phase

__all__ = ["Reference", "reference_row"]


class Reference:
    name = "reference"

    def __init__(self) -> None:
        self.used: list[str] = []

    def effort(self, G, tau, w, l, u, c=None):
        """daqp; Clarabel when daqp gives no answer or one whose torque is off by more than 1e-10
        relative (daqp can lose accuracy when the weights span many decades); the better of the two."""
        from qpsolvers import Problem, solve_problem

        P = np.diag(w)
        q = np.zeros(w.size) if c is None else np.asarray(c, dtype=float)

        def err(x):
            return np.linalg.norm(G @ x - tau) / (1.0 + np.linalg.norm(tau))

        best = None
        sol = solve_problem(Problem(P=P, q=q, A=G, b=tau, lb=l, ub=u), solver="daqp", primal_tol=1e-12)
        if sol.found and sol.x is not None and np.all(np.isfinite(sol.x)):
            best, how = np.asarray(sol.x, dtype=float), "daqp"
            if err(best) <= 1e-10:
                self.used.append(how)
                return best
        with warnings.catch_warnings():  # an infeasible or inaccurate end is reported by the status
            warnings.simplefilter("ignore")
            sol = solve_problem(Problem(P=P, q=q, A=G, b=tau, lb=l, ub=u), solver="clarabel",
                                tol_feas=1e-12, tol_gap_abs=1e-12, tol_gap_rel=1e-12)
        if sol.found and sol.x is not None and np.all(np.isfinite(sol.x)):
            x = np.clip(np.asarray(sol.x, dtype=float), l, u)
            if best is None or err(x) < err(best):
                best, how = x, "clarabel"
        if best is not None:
            self.used.append(how)
        return best

    def least_residual(self, G, T, a, l, u):
        from scipy.optimize import lsq_linear  # here, not at import: scipy.optimize costs 0.1 s

        sa = np.sqrt(a)
        res = lsq_linear(sa[:, None] * G, sa * T, bounds=(l, u), method="bvls", tol=1e-15, max_iter=1000)
        self.used.append("bvls")
        return np.clip(res.x, l, u)


def reference_row(qp: BoundedQP, i: int = 0) -> tuple[np.ndarray, bool, str]:
    """Row i of ``qp``: (F (n,) N, attainable, how — the methods used, e.g. ``bvls+daqp``)."""
    G, T = qp.G_row(i), qp.T[i]
    l, u, c = qp.lower_row(i), qp.upper_row(i), qp.linear_row(i)
    var = u - l > 0
    F = l.copy()
    if not var.any():
        return F, bool(np.linalg.norm(G @ F - T) <= qp.torque_tol[i]), "pinned"
    ref = Reference()
    x, att = two_phase(ref, G[:, var], T - G[:, ~var] @ l[~var], qp.weights[var], l[var], u[var],
                       qp.axis_weights, float(qp.torque_tol[i]), c[var])
    if x is not None:
        F[var] = x
    how = "+".join(dict.fromkeys(ref.used)) or "lstsq"
    return F, att, how
