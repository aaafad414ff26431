"""The backend registry of the bounded QP (:class:`~._qp_problem.BoundedQP` → named backend →
:class:`~._qp_problem.QPSolution`), built from the imports that succeed, as qpsolvers does.

* ``dual_newton`` (default; alias ``active_set``, its former name): the project's batched engine —
  one compiled row kernel (:mod:`._qp_kernel`): a dual semi-smooth Newton method whose last step is
  an exact active-set solve, with facet enumeration of the attainable zonotope for unattainable
  torques, every row certified (:mod:`._qp_engine`);
* ``clarabel``, ``osqp``, ``daqp``, ``quadprog`` (through qpsolvers) and ``cvxpy`` (with Clarabel):
  third-party solvers, one row per call, behind the shared two-phase driver (:mod:`._qp_two_phase`).

Every backend may leave rows unsolved; :mod:`._qp_solve` re-solves them with the reference and
certifies every answer with the one certificate (:mod:`allocator._certify`).
"""

from __future__ import annotations

import importlib
import warnings
from functools import lru_cache
from typing import Any

import numpy as np

from .._certify import certify_rows
from .._errors import UnknownBackendError
from ._qp_problem import BoundedQP, QPSolution
from ._qp_two_phase import accept, two_phase

__all__ = ["Backend", "DualNewton", "RowBackend", "KNOWN_BACKENDS", "ALIASES", "DEFAULT_BACKEND",
           "available_backends", "get_backend", "canonical_backend", "ALL_BACKENDS", "solve_row_with"]

DEFAULT_BACKEND = "dual_newton"
#: Every backend this package knows, whether or not its package imports here (default first).
KNOWN_BACKENDS = ("dual_newton", "clarabel", "osqp", "daqp", "quadprog", "cvxpy")
ALL_BACKENDS = KNOWN_BACKENDS  # former name, kept for importers
#: Accepted old names: ``active_set`` was the default backend's name before it was named for its method.
ALIASES = {"active_set": "dual_newton"}
_QPSOLVERS = ("clarabel", "osqp", "daqp", "quadprog")
_PD_ONLY = ("daqp", "quadprog")
_SPARSE = ("clarabel", "osqp")
_SETTINGS: dict[str, dict[str, Any]] = {
    "clarabel": {"tol_feas": 1e-11, "tol_gap_abs": 1e-11, "tol_gap_rel": 1e-11, "max_iter": 500},
    "osqp": {"eps_abs": 1e-11, "eps_rel": 1e-11, "polish": True, "max_iter": 200000, "verbose": False},
    "daqp": {},
    "quadprog": {},
}


class Backend:
    """A named solver of :class:`BoundedQP`. ``solve`` returns a :class:`QPSolution` whose ``solved``
    marks the rows it certified; the others are the caller's (the reference)."""

    name: str
    description: str

    def solve(self, qp: BoundedQP) -> QPSolution:  # pragma: no cover - interface
        raise NotImplementedError


class DualNewton(Backend):
    name = "dual_newton"
    description = ("Compiled dual semi-smooth Newton method with an exact active-set finish; unattainable "
                   "torques by facet enumeration of the attainable set; one pass over the rows.")

    def solve(self, qp: BoundedQP) -> QPSolution:
        from ._qp_engine import solve_exact

        return solve_exact(qp)


class RowBackend(Backend):
    """A third-party solver answering one row per call through the shared two-phase driver. Pinned
    muscles (l = u) are eliminated first (several solvers reject equal bounds); an answer that is
    not an admissible array is discarded (the row stays unsolved), never clipped into shape."""

    def __init__(self, name: str, description: str):
        self.name, self.description = name, description

    def row(self, G, T, w, l, u, a, tol, c=None):
        """(x or None, attainable) on non-pinned muscles; ``tol`` the absolute torque tolerance, N·mm;
        c the linear term (1/N) or None."""
        if self.name == "cvxpy":
            return _cvxpy_row(G, T, w, l, u, a, tol, c)
        return _qpsolvers_row(self.name, G, T, w, l, u, a, tol, c)

    def solve(self, qp: BoundedQP) -> QPSolution:
        N, n = qp.n_rows, qp.n_muscles
        out = QPSolution.empty(N, n, self.name)
        row = solve_row_with(self.name)
        tt = qp.torque_tol
        got = np.zeros(N, dtype=bool)
        for i in range(N):
            x, _ = row(qp.G_row(i), qp.T[i], qp.weights, qp.lower_row(i), qp.upper_row(i), qp.axis_weights,
                       float(tt[i]), None if qp.linear is None else qp.linear_row(i))
            if x is not None:
                out.forces[i], got[i] = x, True
        idx = np.flatnonzero(got)
        if idx.size:
            sub = qp.subset(idx)
            cert, att, ok = certify_rows(sub.G, sub.T, out.forces[idx], qp.weights, sub.lower, sub.upper,
                                         qp.axis_weights, tt[idx], qp.tolerances.force_N, linear=sub.linear)
            out.certificate[idx], out.attainable[idx], out.solved[idx] = cert, att, ok
        return out


def solve_row_with(backend: str):
    """Row solver ``f(G, T, w, l, u, a, tol, c=None) -> (F or None, attainable)`` of a registered
    per-row backend on the full muscle set (pinned muscles eliminated; answers validated by
    :func:`accept`; c (n,) 1/N the linear term)."""
    be = get_backend(backend)
    if not isinstance(be, RowBackend):
        raise UnknownBackendError("backend", f"{backend!r} is not a per-row backend",
                                  choices=[b for b in available_backends() if isinstance(get_backend(b), RowBackend)])

    def solve(G, T, w, l, u, a, tol, c=None):
        var = u - l > 0
        F = l.copy()
        if not var.any():
            return F, bool(np.linalg.norm(G @ F - T) <= tol)
        try:
            x, att = be.row(G[:, var], T - G[:, ~var] @ l[~var], w[var], l[var], u[var], a, tol,
                            None if c is None else c[var])
        except Exception:  # noqa: BLE001 - a third-party solver that raises is a failed row: the reference answers
            return None, False
        x = accept(x, l[var], u[var])
        if x is None:
            return None, False
        F[var] = x
        return F, bool(att)

    return solve


# ------------------------------------------------------------------ qpsolvers
def _qp_solve(solver: str, P, A, b, lb, ub, q=None) -> np.ndarray | None:
    from qpsolvers import Problem, solve_problem
    from scipy.sparse import csc_matrix

    if solver in _SPARSE:
        P, A = csc_matrix(P), csc_matrix(A)
    prob = Problem(P=P, q=np.zeros(P.shape[0]) if q is None else q, A=A, b=b, lb=lb, ub=ub)
    try:
        with warnings.catch_warnings():
            # Infeasibility is expected for unattainable torques; the status tells us.
            warnings.simplefilter("ignore")
            sol = solve_problem(prob, solver=solver, **_SETTINGS[solver])
    except Exception:  # noqa: BLE001 - a solver that raises is a failed solve, reported by status
        return None
    if not sol.found or sol.x is None or not np.all(np.isfinite(sol.x)):
        return None
    return np.asarray(sol.x, dtype=float)


class _Qpsolvers:
    """The two primitives of :mod:`._qp_two_phase` through one qpsolvers solver."""

    def __init__(self, solver: str):
        self.name = solver

    def effort(self, G, tau, w, l, u, c=None):
        return _qp_solve(self.name, np.diag(w), G, tau, l, u, c)

    def least_residual(self, G, T, a, l, u):
        # min Σ aₖ sₖ²  s.t.  G x + s = T, l ≤ x ≤ u  (x, s) — the slack form every QP solver takes.
        m = w_size = G.shape[1]
        reg = 1e-12 if self.name in _PD_ONLY else 0.0  # daqp and quadprog need P positive definite
        P = np.zeros((m + 3, m + 3))
        P[:m, :m] = reg * np.eye(w_size)
        P[m:, m:] = np.diag(a)
        A = np.hstack([G, np.eye(3)])
        big = np.full(3, np.inf) if self.name != "quadprog" else np.full(3, 1e12)
        y = _qp_solve(self.name, P, A, T, np.concatenate([l, -big]), np.concatenate([u, big]))
        return None if y is None else y[:m]


def _qpsolvers_row(solver: str, G, T, w, l, u, a, tol, c=None):
    """One row through qpsolvers' ``solver`` (the two-phase driver); (x or None, attainable)."""
    return two_phase(_Qpsolvers(solver), G, T, w, l, u, a, tol, c)


# ------------------------------------------------------------------ cvxpy
class _CvxpyCache:
    """Parametrised cvxpy problems, built once per shape and DPP-compiled: the effort problem per
    (equations, muscles), the least-residual problem per muscle count."""

    def __init__(self) -> None:
        self._effort: dict[tuple[int, int], Any] = {}
        self._error: dict[int, Any] = {}

    def effort(self, r: int, m: int):
        if (r, m) not in self._effort:
            import cvxpy as cp

            x = cp.Variable(m)
            Gp, Tp, sw = cp.Parameter((r, m)), cp.Parameter(r), cp.Parameter(m, nonneg=True)
            lp, up, cq = cp.Parameter(m), cp.Parameter(m), cp.Parameter(m)
            # Σ wᵢxᵢ² + 2 cᵀx = 2 (½ xᵀWx + cᵀx)
            prob = cp.Problem(cp.Minimize(cp.sum_squares(cp.multiply(sw, x)) + 2 * cq @ x),
                              [Gp @ x == Tp, x >= lp, x <= up])
            self._effort[(r, m)] = (x, Gp, Tp, sw, lp, up, cq, prob)
        return self._effort[(r, m)]

    def error(self, m: int):
        if m not in self._error:
            import cvxpy as cp

            x = cp.Variable(m)
            SG, sT = cp.Parameter((3, m)), cp.Parameter(3)  # √a ⊙ G and √a ⊙ T (keeps the problem DPP)
            lp, up = cp.Parameter(m), cp.Parameter(m)
            prob = cp.Problem(cp.Minimize(cp.sum_squares(SG @ x - sT)), [x >= lp, x <= up])
            self._error[m] = (x, SG, sT, lp, up, prob)
        return self._error[m]


_CVXPY = _CvxpyCache()
_CVXPY_KW = {"tol_feas": 1e-11, "tol_gap_abs": 1e-11, "tol_gap_rel": 1e-11, "warm_start": False}


class _Cvxpy:
    name = "cvxpy"

    def effort(self, G, tau, w, l, u, c=None):
        import cvxpy as cp

        x, Gp, Tp, sw, lp, up, cq, prob = _CVXPY.effort(*G.shape)
        Gp.value, Tp.value, sw.value, lp.value, up.value = G, tau, np.sqrt(w), l, u
        cq.value = np.zeros(w.size) if c is None else c
        try:
            prob.solve(solver=cp.CLARABEL, **_CVXPY_KW)
        except cp.error.SolverError:
            return None
        if prob.status not in ("optimal", "optimal_inaccurate") or x.value is None:
            return None
        return np.asarray(x.value, dtype=float)

    def least_residual(self, G, T, a, l, u):
        import cvxpy as cp

        x, SG, sT, lp, up, prob = _CVXPY.error(G.shape[1])
        sa = np.sqrt(a)
        SG.value, sT.value, lp.value, up.value = sa[:, None] * G, sa * T, l, u
        try:
            prob.solve(solver=cp.CLARABEL, **_CVXPY_KW)
        except cp.error.SolverError:
            return None
        return None if x.value is None else np.asarray(x.value, dtype=float)


def _cvxpy_row(G, T, w, l, u, a, tol, c=None):
    """One row through cvxpy with Clarabel (the two-phase driver); (x or None, attainable)."""
    return two_phase(_Cvxpy(), G, T, w, l, u, a, tol, c)


# ------------------------------------------------------------------ registry
_DESCRIPTIONS = {
    "clarabel": "Clarabel interior-point QP (through qpsolvers), one row per call.",
    "osqp": "OSQP operator-splitting QP with solution polishing (through qpsolvers), one row per call.",
    "daqp": "DAQP dual active-set QP (through qpsolvers), one row per call.",
    "quadprog": "quadprog Goldfarb–Idnani dual active-set QP (through qpsolvers), one row per call.",
    "cvxpy": "cvxpy modelling layer with the Clarabel solver, one row per call.",
}


@lru_cache(maxsize=None)
def _backend(name: str) -> Backend | None:
    """The backend ``name`` (a :data:`KNOWN_BACKENDS` entry) if its package imports here, else None.

    Each check imports only that backend's package, when it is first asked for: the default
    ``dual_newton`` imports nothing, so one CLI allocation or a service worker never pays for
    qpsolvers (scipy.sparse, 0.5 s) or cvxpy (scipy.stats, 1 s) it does not use."""
    if name == DEFAULT_BACKEND:
        return DualNewton()
    if name in _QPSOLVERS:
        try:
            import qpsolvers
        except ImportError:  # pragma: no cover - qpsolvers is a dependency
            return None
        return RowBackend(name, _DESCRIPTIONS[name]) if name in qpsolvers.available_solvers else None
    if name == "cvxpy":
        try:
            cp = importlib.import_module("cvxpy")
        except ImportError:  # pragma: no cover
            return None
        return RowBackend("cvxpy", _DESCRIPTIONS["cvxpy"]) if "CLARABEL" in cp.installed_solvers() else None
    return None


def _registry() -> dict[str, Backend]:
    """Every installed backend, default first (imports every backend's package)."""
    return {b: be for b in KNOWN_BACKENDS if (be := _backend(b)) is not None}


def available_backends() -> tuple[str, ...]:
    """Backends whose packages import on this machine, default first (aliases not listed: :data:`ALIASES`)."""
    return tuple(_registry())


def canonical_backend(name: Any, field: str = "options.backend") -> str:
    """The registered name for ``name`` (aliases resolved). Raises :class:`UnknownBackendError` naming
    the valid choices: unknown, or known but not installed here."""
    if isinstance(name, str):
        name = ALIASES.get(name, name)
    if not isinstance(name, str) or name not in KNOWN_BACKENDS:
        raise UnknownBackendError(field, f"unknown backend {name!r}", choices=available_backends() + tuple(ALIASES))
    if _backend(name) is None:
        raise UnknownBackendError(field, f"backend {name!r} is not installed", choices=available_backends() + tuple(ALIASES))
    return name


def get_backend(name: str) -> Backend:
    return _backend(canonical_backend(name))  # type: ignore[return-value]  # canonical: installed
