"""The batched exact engine of ``nonnegative_qp`` (backend ``dual_newton``, alias ``active_set``):
one compiled row kernel for every row, certified.

Units: G in mm (λ-scaled moment arms), T in N·mm, F in N. Every row goes through the compiled
kernel of :mod:`._qp_kernel`:

1. attainable rows: the dual semi-smooth Newton method — a converged row has ‖G F − T‖ within the
   torque tolerance, and F = clip(W⁻¹(Gᵀν − c), l, u) satisfies the certificate's box, stationarity
   and sign conditions exactly by construction (its certificate is the torque term,
   ‖G F − T‖ / (1 + ‖T‖));
2. unattainable rows (proven by a separating multiplier or the kernel's facet margin): the exact
   lexicographic solution by facet enumeration (:func:`._qp_kernel._facet_project`), checked by the certificate's phase-1 and box
   conditions and the uniqueness of the phase-2 solution (:func:`~._qp_zonotope.certify_unattainable`),
   accepted up to ``THRESHOLDS.kkt``.

Rows that none of this certifies — geometry not in general position (parallel or coplanar moment
columns, rank-deficient G) for unattainable torques, rows on which Newton reached its iteration
limit — are returned as unsolved, for the caller to re-solve with the reference and count
(:mod:`._qp_solve`).
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from .._certify import THRESHOLDS
from ._qp_problem import BoundedQP, QPSolution
from ._qp_zonotope import certify_unattainable

__all__ = ["solve_exact", "newton_target", "worker_count"]

#: Smallest chunk worth a thread of its own.
MIN_CHUNK = 4096


def solve_exact(qp: BoundedQP, *, max_iter: int = 40) -> QPSolution:
    """Solve the lexicographic bounded QP for every row of ``qp`` (G (N|1, 3, n), T (N, 3) N·mm).

    Newton aims at ``torque_rel``·‖T‖ (scale-free) and accepts the torque tolerance
    ``torque_rel``·(1 + ‖T‖) (N·mm) at the iteration limit; ``force_N`` is the at-bound distance of the
    unattainable-row certificate. Rows it does not certify are returned unsolved."""
    G, T = qp.G, qp.T
    N, n = T.shape[0], G.shape[2]
    out = QPSolution.empty(N, n, "dual_newton")
    if N == 0:
        return out
    scale = qp.torque_scale
    tol_abs = qp.torque_tol
    target = newton_target(qp, scale)
    # (A vectorised facet-margin pre-test for one shared G, letting proven-unattainable rows skip
    # Newton, was measured to cost more than it saved: 2.4 vs 1.0 µs/row on attainable rows, 3.9 vs
    # 2.8 with 10 % unattainable, 100 000 rows, same process.)
    from ._qp_kernel import CONVERGED, UNATTAINABLE  # the kernels bring numba: imported on first solve

    F, res, code = _kernel_rows(G, T, qp, target, tol_abs, max_iter)
    conv = code == CONVERGED
    if conv.all():  # the common case: every row answered, no gather or scatter
        out.forces, out.certificate, out.solved[:] = F, res / scale, True
        return out
    out.forces[:] = F
    out.certificate[conv] = res[conv] / scale[conv]
    out.solved[conv] = True
    un = np.flatnonzero(code == UNATTAINABLE)
    if un.size:
        sub = qp.subset(un)
        l, u = sub.bounds_rows()
        Gc = G[0] if qp.shared else np.transpose(sub.G, (1, 2, 0))
        lc, uc = (l, u) if l.ndim == 1 else (l.T, u.T)
        viol, unique = certify_unattainable(Gc, sub.T.T, F[un].T, lc, uc, qp.axis_weights, qp.tolerances.force_N)
        # Accepted: certified, and truly beyond the torque tolerance (else attainable: the reference).
        good = unique & (viol <= THRESHOLDS.kkt) & (res[un] > tol_abs[un])
        sel = un[good]
        out.certificate[sel] = viol[good]
        out.attainable[sel] = False
        out.solved[sel] = True
    return out


def newton_target(qp: BoundedQP, scale: np.ndarray) -> np.ndarray:
    """(N,) torque residual Newton aims at, N·mm: tol·‖T‖ (scale-free, so tiny torques are solved as
    accurately as large ones), plus the rounding of G F when lower bounds or a linear term make the
    forces nonzero at zero torque (Σ ‖gₖ‖ (|lₖ| + min(|cₖ|/wₖ, |uₖ|)))."""
    target = qp.tolerances.torque_rel * (scale - 1.0)
    l = qp.lower
    size = np.abs(l) if np.any(l) else None
    if qp.linear is not None:
        pull = np.minimum(np.abs(qp.linear) / qp.weights, np.abs(qp.upper))
        size = pull if size is None else size + pull
    if size is not None:
        gn = np.sqrt(np.sum(qp.G * qp.G, axis=1))  # (N|1, n)
        gl = np.sum(gn * size, axis=1) if size.ndim == 2 else gn @ size
        target = target + 100 * np.finfo(float).eps * gl
    return target


def _kernel_rows(G, T, qp: BoundedQP, target, accept, max_iter: int):
    """The compiled kernel over the rows (separation tests and facet projection on), in threads of
    ≥ MIN_CHUNK rows when ``ALLOCATOR_THREADS`` allows (the kernel releases the GIL)."""
    from ._qp_kernel import newton_kernel

    w, l, u, c, a = qp.weights, qp.lower, qp.upper, qp.linear, qp.axis_weights
    N = T.shape[0]
    workers = min(worker_count(), max(1, N // MIN_CHUNK))
    if workers <= 1:
        return newton_kernel(G, T, w, l, u, target, accept, max_iter, True, c, a)
    edges = np.linspace(0, N, workers + 1).round().astype(int)
    parts = list(zip(edges[:-1], edges[1:]))
    shared = G.shape[0] == 1

    def one(p):
        s, e = p
        return newton_kernel(G if shared else G[s:e], T[s:e], w, part(l, s, e), part(u, s, e), target[s:e],
                             accept[s:e], max_iter, True, None if c is None else part(c, s, e), a)

    def part(x, s, e):
        return x if x.ndim == 1 else x[s:e]

    with ThreadPoolExecutor(workers) as pool:
        got = list(pool.map(one, parts))
    return tuple(np.concatenate([g[k] for g in got]) for k in range(3))


def worker_count() -> int:
    """Threads for the chunks: ``ALLOCATOR_THREADS`` (a positive integer, or ``auto`` for the CPUs
    this process may use); default 1. Measured on a shared 2-core machine, a second thread did not
    pay (the engine's passes are memory-bound, and the service already runs requests side by side),
    so it is opt-in."""
    env = os.environ.get("ALLOCATOR_THREADS", "").strip().lower()
    if env == "auto":
        try:
            return max(1, len(os.sched_getaffinity(0)))
        except AttributeError:  # pragma: no cover - not Linux
            return max(1, os.cpu_count() or 1)
    try:
        return max(1, int(env)) if env else 1
    except ValueError:
        return 1


