"""Third-party per-row backends for the nonnegative QP, and the backend registry.

Each backend solves the same lexicographic problem as the project's engine, one row per call:
first ``min ½ FᵀWF  s.t. G F = T, l ≤ F ≤ u``; if the solver finds it infeasible, phase 1
``min Σ aₖ sₖ²  s.t. G F + s = T, l ≤ F ≤ u`` gives the least-residual torque τ* = G F, then phase 2
solves the first problem with T replaced by τ*. Muscles pinned by ``lower == upper`` are eliminated
first (several solvers reject equal bounds).
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable
from functools import lru_cache
from typing import Any

import numpy as np

__all__ = ["available_backends", "ALL_BACKENDS", "solve_row_with"]

ALL_BACKENDS = ("active_set", "clarabel", "osqp", "daqp", "quadprog", "cvxpy")
_QPSOLVERS = ("clarabel", "osqp", "daqp", "quadprog")
_PD_ONLY = ("daqp", "quadprog")
_SPARSE = ("clarabel", "osqp")
_SETTINGS: dict[str, dict[str, Any]] = {
    "clarabel": {"tol_feas": 1e-11, "tol_gap_abs": 1e-11, "tol_gap_rel": 1e-11, "max_iter": 500},
    "osqp": {"eps_abs": 1e-11, "eps_rel": 1e-11, "polish": True, "max_iter": 200000, "verbose": False},
    "daqp": {},
    "quadprog": {},
}


@lru_cache(maxsize=1)
def available_backends() -> tuple[str, ...]:
    """Backends whose packages import on this machine (``active_set`` is always there)."""
    out = ["active_set"]
    try:
        import qpsolvers

        out += [b for b in _QPSOLVERS if b in qpsolvers.available_solvers]
    except ImportError:  # pragma: no cover - qpsolvers is a dependency
        pass
    try:
        cp = importlib.import_module("cvxpy")
        if "CLARABEL" in cp.installed_solvers():
            out.append("cvxpy")
    except ImportError:  # pragma: no cover
        pass
    return tuple(out)


def _qp_solve(solver: str, P: np.ndarray, A: np.ndarray, b: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray | None:
    from qpsolvers import Problem, solve_problem
    from scipy.sparse import csc_matrix

    if solver in _SPARSE:
        P, A = csc_matrix(P), csc_matrix(A)
    prob = Problem(P=P, q=np.zeros(P.shape[0]), A=A, b=b, lb=lb, ub=ub)
    try:
        with warnings.catch_warnings():
            # Infeasibility is expected in phase 0 for unattainable torques; the status tells us.
            warnings.simplefilter("ignore")
            sol = solve_problem(prob, solver=solver, **_SETTINGS[solver])
    except Exception:  # noqa: BLE001 - a solver that raises is a failed solve, reported by status
        return None
    if not sol.found or sol.x is None or not np.all(np.isfinite(sol.x)):
        return None
    return np.asarray(sol.x, dtype=float)


def _qpsolvers_row(solver: str, G, T, w, l, u, a, tol):
    m = w.size
    x = _qp_solve(solver, np.diag(w), G, T, l, u)
    if x is not None and np.linalg.norm(G @ x - T) <= max(tol, 1e-7 * (1 + np.linalg.norm(T))):
        return x, True
    reg = 1e-12 if solver in _PD_ONLY else 0.0
    P1 = np.zeros((m + 3, m + 3))
    P1[:m, :m] = reg * np.diag(w)
    P1[m:, m:] = np.diag(a)
    A1 = np.hstack([G, np.eye(3)])
    inf = np.full(3, np.inf) if solver != "quadprog" else np.full(3, 1e12)
    y = _qp_solve(solver, P1, A1, T, np.concatenate([l, -inf]), np.concatenate([u, inf]))
    if y is None:
        return None, False
    tau = G @ y[:m]
    x = _qp_solve(solver, np.diag(w), G, tau, l, u)
    if x is None:
        x = np.clip(y[:m], l, u)
    return x, bool(np.linalg.norm(tau - T) <= tol)


class _CvxpyCache:
    """Parametrised cvxpy problems, one set per number of free muscles (built once, DPP-compiled)."""

    def __init__(self) -> None:
        self._by_m: dict[int, Any] = {}

    def get(self, m: int):
        if m not in self._by_m:
            import cvxpy as cp

            x = cp.Variable(m)
            Gp, Tp = cp.Parameter((3, m)), cp.Parameter(3)
            sw = cp.Parameter(m, nonneg=True)
            SG, sT = cp.Parameter((3, m)), cp.Parameter(3)  # √a ⊙ G and √a ⊙ T (keeps the problem DPP)
            lp, up = cp.Parameter(m), cp.Parameter(m)
            box = [x >= lp, x <= up]
            effort = cp.Problem(cp.Minimize(cp.sum_squares(cp.multiply(sw, x))), [Gp @ x == Tp] + box)
            error = cp.Problem(cp.Minimize(cp.sum_squares(SG @ x - sT)), box)
            self._by_m[m] = (x, Gp, Tp, sw, SG, sT, lp, up, effort, error)
        return self._by_m[m]


_CVXPY = _CvxpyCache()


def _cvxpy_row(G, T, w, l, u, a, tol):
    import cvxpy as cp

    x, Gp, Tp, sw, SG, sT, lp, up, effort, error = _CVXPY.get(w.size)
    sa = np.sqrt(a)
    Gp.value, Tp.value, sw.value, lp.value, up.value = G, T, np.sqrt(w), l, u
    SG.value, sT.value = sa[:, None] * G, sa * T
    kw = {"solver": cp.CLARABEL, "tol_feas": 1e-11, "tol_gap_abs": 1e-11, "tol_gap_rel": 1e-11}
    try:
        effort.solve(**kw)
        if effort.status in ("optimal", "optimal_inaccurate") and x.value is not None:
            xv = np.asarray(x.value, dtype=float)
            if np.linalg.norm(G @ xv - T) <= max(tol, 1e-7 * (1 + np.linalg.norm(T))):
                return xv, True
        error.solve(**kw)
        if x.value is None:
            return None, False
        tau = G @ np.asarray(x.value, dtype=float)
        fallback = np.clip(np.asarray(x.value, dtype=float), l, u)
        Tp.value = tau
        effort.solve(**kw)
        xv = fallback if x.value is None else np.asarray(x.value, dtype=float)
        return xv, bool(np.linalg.norm(tau - T) <= tol)
    except cp.error.SolverError:
        return None, False


def solve_row_with(backend: str) -> Callable[..., tuple[np.ndarray | None, bool]]:
    """Row solver ``f(G, T, w, l, u, a, tol) -> (F or None, attainable)`` for a third-party backend.

    Pinned muscles (``l == u``) are eliminated before the solver sees the problem.
    """
    inner = _cvxpy_row if backend == "cvxpy" else (lambda *args: _qpsolvers_row(backend, *args))

    def solve(G, T, w, l, u, a, tol):
        var = u - l > 0
        F = l.copy()
        if not var.any():
            return F, bool(np.linalg.norm(G @ F - T) <= tol)
        try:
            x, att = inner(G[:, var], T - G[:, ~var] @ l[~var], w[var], l[var], u[var], a, tol)
            x = None if x is None else np.asarray(x, dtype=float)
        except Exception:  # noqa: BLE001 - a third-party solver that raises is a failed row: the reference answers
            return None, False
        # A solver answer outside the box by more than its tolerance is garbage, not noise to clip;
        # so is one of the wrong shape or with NaN/inf (comparisons with NaN are False, so test it).
        if (x is None or x.shape != (int(var.sum()),) or not np.all(np.isfinite(x))
                or np.any(x < l[var] - 1e-7) or np.any(x > u[var] + 1e-7)):
            return None, False
        F[var] = np.clip(x, l[var], u[var])
        return F, att

    return solve
