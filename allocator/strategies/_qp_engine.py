"""The batched exact engine of ``nonnegative_qp`` (backend ``active_set``): chunked, certified.

For each chunk of rows (``CHUNK`` rows, component-major so every operation is a contiguous pass):

1. the *margin* test of :class:`~._qp_zonotope.Zonotope` splits the rows: a margin above the torque
   tolerance proves T unattainable; every other row goes to
2. the dual semi-smooth Newton method of :mod:`._qp_dual` — a converged row has ‖G F − T‖ below the
   tolerance and satisfies the other KKT conditions by construction (its certificate is that
   residual, relative to 1 + ‖T‖);
3. unattainable rows (and Newton rows that did not converge, if they turn out to be unattainable) get
   the exact lexicographic solution by facet enumeration, checked by
   :func:`~._qp_zonotope.certify_unattainable` (certificate: the largest relative KKT violation).

Rows that none of this certifies — geometry not in general position (parallel or coplanar moment
columns, rank-deficient G), attainable rows on which Newton did not converge — are returned as
unsolved, for the caller to re-solve with the reference and count.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext
from dataclasses import dataclass

import numpy as np

from ._qp_dual import CHUNK, RowGeometry, SharedGeometry, newton_rows
from ._qp_zonotope import Zonotope, certify_unattainable

__all__ = ["EngineResult", "solve_exact", "worker_count", "CERTIFY_TOL"]

#: Relative KKT violation up to which a lexicographic (unattainable) row is accepted.
CERTIFY_TOL = 1e-7
#: Smallest chunk worth a thread of its own.
MIN_CHUNK = 4096


@dataclass
class EngineResult:
    forces: np.ndarray  # (N, n) N
    certificate: np.ndarray  # (N,) relative KKT violation (NaN where unsolved)
    attainable: np.ndarray  # (N,) bool
    solved: np.ndarray  # (N,) bool: certified by the engine


def solve_exact(
    G: np.ndarray,
    T: np.ndarray,
    w: np.ndarray,
    l: np.ndarray,
    u: np.ndarray,
    a: np.ndarray,
    tol_abs: np.ndarray,
    *,
    tol: float = 1e-9,
    max_iter: int = 40,
) -> EngineResult:
    """Solve the lexicographic bounded QP for G (N|1, 3, n), T (N, 3) N·mm.

    ``tol_abs`` (N,) N·mm is the torque tolerance per row (``tol`` × (1 + ‖T‖)); ``tol`` (N) is
    also the at-bound threshold of the unattainable-row certificate."""
    N, n = T.shape[0], G.shape[2]
    shared = G.shape[0] == 1
    geo_s = SharedGeometry(G[0], w) if shared else None
    zon_s = Zonotope(G[0], l, u, a) if shared else None
    out = EngineResult(np.empty((N, n)), np.full(N, np.nan), np.ones(N, dtype=bool), np.zeros(N, dtype=bool))

    def run(bounds: tuple[int, int]) -> None:
        s, e = bounds
        Tc = np.ascontiguousarray(T[s:e].T)
        if shared:
            geo, zon, Gc = geo_s, zon_s, G[0]
        else:
            Gc = np.ascontiguousarray(np.transpose(G[s:e], (1, 2, 0)))  # (3, n, m)
            geo = RowGeometry(Gc, w, layout="anm")
            zon = Zonotope(Gc, l, u, a)
        Fc, cert, att, ok = _chunk(geo, zon, Gc, Tc, w, l, u, a, tol_abs[s:e], tol, max_iter)
        out.forces[s:e] = Fc.T
        out.certificate[s:e], out.attainable[s:e], out.solved[s:e] = cert, att, ok

    chunks = _chunks(N)
    workers = min(worker_count(), len(chunks))
    with _single_threaded_blas(N):
        if workers > 1:
            # numpy and BLAS release the GIL inside their loops; chunks write disjoint rows.
            with ThreadPoolExecutor(workers) as pool:
                list(pool.map(run, chunks))
        else:
            for c in chunks:
                run(c)
    return out


_BLAS = None


def _single_threaded_blas(N: int):
    """BLAS limited to one thread for large batches. The engine's matrix products are skinny
    ((n, 3) × (3, m)); OpenBLAS would split them over threads that then spin and compete with the
    engine's own element-wise passes (measured: several times slower on a loaded 2-core machine).
    Small batches skip the (≈ 0.1 ms) limit switch."""
    global _BLAS
    if N < 2 * MIN_CHUNK:
        return nullcontext()
    if _BLAS is None:
        from threadpoolctl import ThreadpoolController

        _BLAS = ThreadpoolController()
    return _BLAS.limit(limits=1, user_api="blas")


def worker_count() -> int:
    """Threads for the chunks: ``ALLOCATOR_THREADS`` if set, else the CPUs this process may use."""
    env = os.environ.get("ALLOCATOR_THREADS")
    if env:
        try:
            return max(1, int(env))
        except ValueError:
            pass
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _chunks(N: int) -> list[tuple[int, int]]:
    """Equal chunks of at most CHUNK rows; at least one per worker when there are enough rows."""
    k = -(-N // CHUNK)
    k = max(k, min(worker_count(), N // MIN_CHUNK))
    edges = np.linspace(0, N, max(k, 1) + 1).round().astype(int)
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def _chunk(geo, zon: Zonotope, Gc, Tc, w, l, u, a, tol_abs, tol, max_iter):
    n, m = Gc.shape[1], Tc.shape[1]
    scale = 1.0 + np.sqrt(np.einsum("am,am->m", Tc, Tc))
    F = np.empty((n, m))
    cert = np.full(m, np.nan)
    att = np.ones(m, dtype=bool)
    ok = np.zeros(m, dtype=bool)
    margin = zon.margin(Tc)
    full = np.broadcast_to(zon.full_rank, (m,))
    outside = full & (margin > tol_abs)  # a fresh array (written to below)
    inside = np.flatnonzero(~outside)
    if inside.size:
        allin = inside.size == m
        g = geo if allin else geo.take(inside)
        Ti = Tc if allin else np.take(Tc, inside, axis=1)
        # Newton aims at tol·‖T‖ (scale-free, so tiny torques are solved as accurately as large
        # ones; plus the rounding of G l when lower bounds are nonzero) and accepts the documented
        # tol·(1 + ‖T‖) only if the iteration limit is reached.
        gl = np.abs(l) @ np.sqrt(np.sum(Gc * Gc, axis=0))  # Σ ‖gₖ‖ |lₖ|: scalar, or (m,) per row
        target = tol * (scale - 1.0) + 100 * np.finfo(float).eps * gl
        f, res, conv = newton_rows(g, Ti, l, u, np.broadcast_to(target, (m,))[inside], max_iter, tol_abs[inside])
        F[:, inside] = f
        cert[inside] = np.where(conv, res / scale[inside], np.nan)
        ok[inside] = conv
        # Newton rows that did not converge may still be (barely) unattainable.
        nc = inside[~conv]
        outside[nc] = full[nc]
    cand = np.flatnonzero(outside)
    if cand.size:
        z = zon.take(cand)
        gen = np.broadcast_to(z.general, (cand.size,))
        proj = cand[gen]
        if not gen.all():
            z = z.take(np.flatnonzero(gen))
    else:
        proj = cand
    if proj.size:
        Tp = np.take(Tc, proj, axis=1)
        Fp, _ = z.project(Tp)
        Gp = Gc if Gc.ndim == 2 else np.take(Gc, proj, axis=2)
        viol, unique = certify_unattainable(Gp, Tp, Fp, l, u, a, max(tol, 1e-9))
        produced = Gp @ Fp if Gp.ndim == 2 else np.einsum("anm,nm->am", Gp, Fp)
        resid = np.sqrt(np.sum((produced - Tp) ** 2, axis=0))
        good = unique & (viol <= CERTIFY_TOL) & (resid > tol_abs[proj])
        sel = proj[good]
        F[:, sel] = Fp[:, good]
        cert[sel] = viol[good]
        att[sel] = False
        ok[sel] = True
    return F, cert, att, ok
