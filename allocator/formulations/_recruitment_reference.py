"""Reference solution of one row of the recruitment problem, written once in cvxpy for every criterion.

Units as in :mod:`.recruitment`: H (3, n) mm per unit of a, T (3,) N·mm, a activation (or N).

Phase 1 — least weighted torque error over the box, ``min Σ aₖ(H x − T)ₖ²  s.t. l ≤ x ≤ u``, by the
project's exact lexicographic reference (:func:`._qp_reference.reference_row`: BVLS). Its
produced torque τ* is unique, and its gradient Hᵀ(a ⊙ (τ* − T)) fixes every muscle it does not leave
undetermined at the bound it points to; the undetermined muscles R carry the criterion:

Phase 2 — the criterion on R, ``min φ(x_R)  s.t. Qᵀ H_R x_R = Qᵀ (τ* − H_fix x_fix), l_R ≤ x_R ≤ u_R``
(Q an orthonormal basis of range(H_R), so no redundant equality reaches the solver), one
parametrised DPP problem per (criterion, p, |R|, rank) compiled once and solved by Clarabel:

* ``polynomial``: φ = Σ wᵢ xᵢᵖ;
* ``linear``:  φ = Σ wᵢ xᵢ, then ``min Σ xᵢ²`` with Σ wᵢxᵢ ≤ φ* (1 + 1e-10) + 1e-12;
* ``min_max``: φ = maxᵢ wᵢxᵢ, then ``min Σ xᵢ²`` with wᵢxᵢ ≤ φ* (1 + 1e-10) + 1e-12.

The small relative slack of the tie-break keeps its feasible set non-empty whatever the rounding
of φ*; it bounds the criterion's excess over its optimum by 1e-10 relative.
"""

from __future__ import annotations

import threading
from functools import lru_cache
from typing import Any

import numpy as np

from ._qp_problem import BoundedQP, Tolerances
from ._qp_reference import reference_row as qp_reference_row

__all__ = ["reference_row", "cvxpy_available"]

_LOCK = threading.Lock()
_CACHE: dict[tuple, Any] = {}
_SETTINGS = {"tol_feas": 1e-11, "tol_gap_abs": 1e-11, "tol_gap_rel": 1e-11, "max_iter": 400, "warm_start": False}
_SLACK = 1e-10


@lru_cache(maxsize=1)
def cvxpy_available() -> bool:
    try:
        import cvxpy as cp
    except ImportError:  # pragma: no cover - cvxpy is a dependency
        return False
    return "CLARABEL" in cp.installed_solvers()


def _criterion(cp, name: str, p: float, x, w):
    """The criterion φ(x) as a cvxpy expression (the one place every criterion is written)."""
    if name == "polynomial":
        return cp.sum(cp.multiply(w, cp.power(x, p)))
    if name == "linear":
        return w @ x
    return cp.max(cp.multiply(w, x))


def _problems(name: str, p: float, k: int, r: int):
    key = (name, float(p), k, r)
    with _LOCK:
        hit = _CACHE.get(key)
    if hit is not None:
        return hit
    import cvxpy as cp

    x = cp.Variable(k)
    A, b = cp.Parameter((r, k)), cp.Parameter(r)
    w = cp.Parameter(k, nonneg=True)
    lo, up = cp.Parameter(k), cp.Parameter(k)
    cons = [A @ x == b, x >= lo, x <= up]
    main = cp.Problem(cp.Minimize(_criterion(cp, name, p, x, w)), cons)
    cap = cp.Parameter(nonneg=True)
    tie = None
    if name == "linear":
        tie = cp.Problem(cp.Minimize(cp.sum_squares(x)), cons + [w @ x <= cap])
    elif name == "min_max":
        tie = cp.Problem(cp.Minimize(cp.sum_squares(x)), cons + [cp.multiply(w, x) <= cap])
    made = (x, A, b, w, lo, up, cap, main, tie)
    with _LOCK:
        _CACHE[key] = made
    return made


def _phase2(name, p, H, rhs, w, l, u, floor=0.0):
    """The criterion (and tie-break) on the muscles of H (3, k) with H x = rhs. Returns x or None.
    ``floor``: for ``min_max``, the largest wᵢxᵢ of the muscles fixed outside H — the maximum over
    every muscle is max(φ*, floor), and the tie-break's cap is that."""
    import cvxpy as cp

    from scipy.linalg import orth  # here: scipy.linalg costs 0.2 s at import

    Q = orth(H, rcond=1e-10)
    k, r = H.shape[1], Q.shape[1]
    if r == 0:
        return None
    x, A, b, wp, lo, up, cap, main, tie = _problems(name, p, k, r)
    A.value, b.value, wp.value, lo.value, up.value = Q.T @ H, Q.T @ rhs, w, l, u
    try:
        main.solve(solver=cp.CLARABEL, **_SETTINGS)
        if x.value is None or main.status not in ("optimal", "optimal_inaccurate"):
            return None
        if tie is None:
            return np.asarray(x.value, dtype=float)
        phi = max(float(main.value), floor) if name == "min_max" else float(main.value)
        cap.value = max(phi, 0.0) * (1.0 + _SLACK) + 1e-12
        tie.solve(solver=cp.CLARABEL, **_SETTINGS)
        if x.value is None or tie.status not in ("optimal", "optimal_inaccurate"):
            return None
        return np.asarray(x.value, dtype=float)
    except cp.error.SolverError:
        return None


def reference_row(
    name: str, p: float, H: np.ndarray, T: np.ndarray, w: np.ndarray, l: np.ndarray, u: np.ndarray,
    axis_weights: np.ndarray, tol_abs: float,
) -> tuple[np.ndarray | None, bool, str]:
    """One row: returns (x (n,) or None when the solver failed, attainable, backend label)."""
    n = w.size
    # The QP reference takes the torque tolerance relative to 1 + ‖T‖ (tol_abs = tol · (1 + ‖T‖)).
    qp = BoundedQP(H[None], np.asarray(T, dtype=float)[None], np.ones(n), l, u, axis_weights,
                   Tolerances(torque_rel=tol_abs / (1.0 + float(np.linalg.norm(T))), force_N=Tolerances().force_N))
    x0, attainable, _ = qp_reference_row(qp)
    var = u - l > 0
    if attainable:
        R = var
        tau = T
        x = x0.copy()
        x[~var] = l[~var]
    else:
        tau = H @ x0
        d = axis_weights * (tau - T)
        g = H.T @ d
        gscale = np.linalg.norm(H, axis=0) * np.linalg.norm(d)
        inside = (x0 > l + 1e-12 * (1 + np.minimum(u - l, 1.0))) & (x0 < u - 1e-12 * (1 + np.minimum(u - l, 1.0)))
        R = var & ((np.abs(g) <= 1e-9 * np.maximum(gscale, 1e-300)) | inside)
        x = np.where(R, x0, np.where(g > 0, l, u))
        x[~var] = l[~var]
    if not R.any():
        return x, attainable, "reference:bvls"
    idx = np.flatnonzero(R)
    rest = np.flatnonzero(~R)
    rhs = tau - H[:, rest] @ x[rest]
    floor = float(np.max(w[rest] * x[rest], initial=0.0))
    xr = _phase2(name, p, H[:, idx], rhs, w[idx], l[idx], u[idx], floor)
    if xr is None:
        return None, attainable, "reference:cvxpy-failed"
    # Clarabel is an interior-point method: its iterate may sit a rounding error outside the box.
    x[idx] = np.clip(xr, l[idx], u[idx])
    return x, attainable, "reference:cvxpy"
