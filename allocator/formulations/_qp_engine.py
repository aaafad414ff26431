"""The batched exact engine of ``nonnegative_qp`` (backend ``dual_newton``, alias ``active_set``):
chunked, certified.

Units: G in mm (λ-scaled moment arms), T in N·mm, F in N. For each chunk of rows (``CHUNK`` rows,
component-major so every operation is a contiguous pass):

1. which rows are unattainable: with one G for all rows, the *margin* test of
   :class:`~._qp_zonotope.Zonotope` (a margin above the torque tolerance proves T unattainable);
   with one G per row, Newton's own separation test (and the margin for the rows still open after
   a few iterations);
2. the other rows: the dual semi-smooth Newton method of :mod:`._qp_dual` — a converged row has
   ‖G F − T‖ within the torque tolerance, and F = clip(W⁻¹Gᵀν, l, u) satisfies the certificate's
   box, stationarity and sign conditions exactly by construction (so its certificate is the torque
   term, ‖G F − T‖ / (1 + ‖T‖));
3. unattainable rows (and rows Newton did not converge on, if they turn out to be unattainable) get
   the exact lexicographic solution by facet enumeration, checked by the certificate's phase-1 and
   box conditions (:mod:`allocator._certify`) and the uniqueness of the phase-2 solution
   (:func:`~._qp_zonotope.certify_unattainable`), accepted up to ``THRESHOLDS.kkt``.

Rows that none of this certifies — geometry not in general position (parallel or coplanar moment
columns, rank-deficient G), attainable rows on which Newton did not converge — are returned as
unsolved, for the caller to re-solve with the reference and count.
"""

from __future__ import annotations

import os
import threading
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext

import numpy as np

from .._certify import THRESHOLDS, safe_norm
from ._qp_dual import CHUNK, RowGeometry, SharedGeometry, newton_rows
from ._qp_kernel import CONVERGED, newton_kernel
from ._qp_problem import BoundedQP, QPSolution
from ._qp_zonotope import Zonotope, certify_unattainable

__all__ = ["solve_exact", "newton_target", "worker_count"]

#: Smallest chunk worth a thread of its own.
MIN_CHUNK = 4096
#: Newton iterations before open per-row rows get the facet margin test.
_FIRST_ITER = 8


def solve_exact(qp: BoundedQP, *, max_iter: int = 40) -> QPSolution:
    """Solve the lexicographic bounded QP for every row of ``qp`` (G (N|1, 3, n), T (N, 3) N·mm).

    Newton aims at ``torque_rel``·‖T‖ (scale-free) and accepts the torque tolerance
    ``torque_rel``·(1 + ‖T‖) (N·mm) at the iteration limit; ``force_N`` is the at-bound distance of the
    unattainable-row certificate. Rows it does not certify are returned unsolved.

    The compiled row kernel (:mod:`._qp_kernel`) answers first; the rows it hands back — proven or
    possibly unattainable, a singular start, the iteration limit — and, with one shared G, the rows
    the facet margin proves unattainable go to the vectorised path (:func:`_solve_vectorised`)."""
    G, T, l = qp.G, qp.T, qp.lower
    N, n = T.shape[0], G.shape[2]
    shared = G.shape[0] == 1
    out = QPSolution.empty(N, n, "dual_newton")
    if N == 0:
        return out
    scale = qp.torque_scale
    tol_abs = qp.torque_tol
    target = newton_target(qp, scale)
    if qp.extended:
        return _solve_extended(qp, out, target, max_iter)
    if shared:
        _, zon = shared_setup(G[0], qp.weights, l, qp.upper, qp.axis_weights)
        # The facet margin costs one small matrix product per row; rows it proves outside skip Newton.
        rows = np.flatnonzero(~((zon.margin(np.ascontiguousarray(T.T)) > tol_abs) & zon.full_rank))
    else:
        rows = np.arange(N)
    allin = rows.size == N
    Tk = T if allin else T[rows]
    Gk = G if (shared or allin) else G[rows]
    F, res, code = _kernel_rows(Gk, Tk, qp, target if allin else target[rows], tol_abs if allin else tol_abs[rows],
                                max_iter, not shared)
    good = code == CONVERGED
    if allin and good.all():  # the common case: every row answered, no gather or scatter
        out.forces, out.certificate, out.solved[:] = F, res / scale, True
        return out
    done = rows[good]
    out.forces[done] = F[good]
    out.certificate[done] = res[good] / scale[done]
    out.solved[done] = True
    rest = np.flatnonzero(~out.solved)
    if rest.size:
        sub = _solve_vectorised(qp.subset(rest), max_iter=max_iter)
        out.forces[rest], out.certificate[rest] = sub.forces, sub.certificate
        out.attainable[rest], out.solved[rest] = sub.attainable, sub.solved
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


def _solve_extended(qp: BoundedQP, out: QPSolution, target: np.ndarray, max_iter: int) -> QPSolution:
    """Per-row bounds or a linear term: the compiled kernel with its separation tests on every row;
    the rows it does not answer (unattainable, or given up) are left unsolved for the reference."""
    G, T = qp.G, qp.T
    F, res, code = _kernel_rows(G, T, qp, target, qp.torque_tol, max_iter, True)
    good = code == CONVERGED
    out.forces[good] = F[good]
    out.certificate[good] = res[good] / qp.torque_scale[good]
    out.solved[good] = True
    return out


def _kernel_rows(G, T, qp: BoundedQP, target, accept, max_iter: int, detect_outside: bool):
    """The compiled kernel over the rows, in threads of ≥ MIN_CHUNK rows when ``ALLOCATOR_THREADS``
    allows (the kernel releases the GIL)."""
    w, l, u, c = qp.weights, qp.lower, qp.upper, qp.linear
    N = T.shape[0]
    workers = min(worker_count(), max(1, N // MIN_CHUNK))
    if workers <= 1:
        return newton_kernel(G, T, w, l, u, target, accept, max_iter, detect_outside, c)
    edges = np.linspace(0, N, workers + 1).round().astype(int)
    parts = list(zip(edges[:-1], edges[1:]))
    shared = G.shape[0] == 1

    def one(p):
        s, e = p
        return newton_kernel(G if shared else G[s:e], T[s:e], w, part(l, s, e), part(u, s, e), target[s:e],
                             accept[s:e], max_iter, detect_outside, None if c is None else part(c, s, e))

    def part(x, s, e):
        return x if x.ndim == 1 else x[s:e]

    with ThreadPoolExecutor(workers) as pool:
        got = list(pool.map(one, parts))
    return tuple(np.concatenate([g[k] for g in got]) for k in range(3))


def _solve_vectorised(qp: BoundedQP, *, max_iter: int = 40) -> QPSolution:
    """The vectorised path (:mod:`._qp_dual` Newton in chunks, facet enumeration for unattainable
    rows) for every row of ``qp``; see :func:`solve_exact`."""
    G, T, w, l, u, a = qp.G, qp.T, qp.weights, qp.lower, qp.upper, qp.axis_weights
    tol_abs, tol, ftol = qp.torque_tol, qp.tolerances.torque_rel, qp.tolerances.force_N
    N, n = T.shape[0], G.shape[2]
    shared = G.shape[0] == 1
    geo_s, zon_s = shared_setup(G[0], w, l, u, a) if shared else (None, None)
    out = QPSolution.empty(N, n, "dual_newton")

    def run(bounds: tuple[int, int]) -> None:
        s, e = bounds
        Tc = np.ascontiguousarray(T[s:e].T)
        if shared:
            geo, zon, Gc = geo_s, zon_s, G[0]
        else:
            Gc = np.ascontiguousarray(np.transpose(G[s:e], (1, 2, 0)))  # (3, n, m)
            geo = RowGeometry(Gc, w, layout="anm")
            zon = None  # built below for the rows that need it only
        Fc, cert, att, ok = _chunk(geo, zon, Gc, Tc, w, l, u, a, tol_abs[s:e], tol, ftol, max_iter)
        out.forces[s:e] = Fc.T
        out.certificate[s:e], out.attainable[s:e], out.solved[s:e] = cert, att, ok

    chunks = _chunks(N)
    workers = min(worker_count(), len(chunks))
    with _single_threaded_blas(N):
        if len(chunks) == 1:
            run(chunks[0])
        elif workers > 1:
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
    Tiny batches skip the (≈ 2 µs) limit switch."""
    global _BLAS
    if N < 512:
        return nullcontext()
    if _BLAS is None:
        from threadpoolctl import ThreadpoolController

        _BLAS = ThreadpoolController()
    return _BLAS.limit(limits=1, user_api="blas")


_SETUP_CACHE: OrderedDict[bytes, tuple[SharedGeometry, Zonotope]] = OrderedDict()
_SETUP_LOCK = threading.Lock()


def shared_setup(G: np.ndarray, w, l, u, a) -> tuple[SharedGeometry, Zonotope]:
    """Newton tables and zonotope facets of one G (3, n) with its options, cached: a stream of small
    batches at the same gaze (or single requests) reuses them (building them costs ≈ 0.5 ms)."""
    key = b"|".join(np.ascontiguousarray(x, dtype=float).tobytes() for x in (G, w, l, u, a)) + bytes(str(G.shape), "ascii")
    with _SETUP_LOCK:
        hit = _SETUP_CACHE.get(key)
        if hit is not None:
            _SETUP_CACHE.move_to_end(key)
            return hit
    made = (SharedGeometry(G, w), Zonotope(G, l, u, a))
    with _SETUP_LOCK:
        _SETUP_CACHE[key] = made
        while len(_SETUP_CACHE) > 64:
            _SETUP_CACHE.popitem(last=False)
    return made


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


def _chunks(N: int) -> list[tuple[int, int]]:
    """Equal chunks of at most CHUNK rows; at least one per worker when there are enough rows."""
    if N < 2 * MIN_CHUNK:
        return [(0, N)]
    k = -(-N // CHUNK)
    k = max(k, min(worker_count(), N // MIN_CHUNK))
    edges = np.linspace(0, N, max(k, 1) + 1).round().astype(int)
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def _chunk(geo, zon: Zonotope | None, Gc, Tc, w, l, u, a, tol_abs, tol, ftol, max_iter):
    """One chunk: T (3, m); Gc (3, n) shared with its zonotope ``zon``, or (3, n, m) per row with
    ``zon`` None. Returns F (n, m), certificate (m,), attainable (m,), certified (m,)."""
    n, m = Gc.shape[1], Tc.shape[1]
    scale = 1.0 + safe_norm(Tc, axis=0)
    F = np.empty((n, m))
    cert = np.full(m, np.nan)
    att = np.ones(m, dtype=bool)
    ok = np.zeros(m, dtype=bool)
    if zon is not None:
        # Shared G: the facet margin costs one small matrix product per row; rows proven outside
        # skip Newton altogether.
        outside = (zon.margin(Tc) > tol_abs) & zon.full_rank
        inside = np.flatnonzero(~outside)
    else:
        # Per-row G: building every row's facets would cost more than Newton; Newton itself proves
        # the unattainable rows (a separating multiplier), and only those get facets.
        outside = np.zeros(m, dtype=bool)
        inside = np.arange(m)
    if inside.size:
        allin = inside.size == m
        g = geo if allin else geo.take(inside)
        Ti = Tc if allin else np.take(Tc, inside, axis=1)
        # Newton aims at tol·‖T‖ (scale-free, so tiny torques are solved as accurately as large
        # ones; plus the rounding of G l when lower bounds are nonzero) and accepts the documented
        # tol·(1 + ‖T‖) only if the iteration limit is reached.
        target = tol * (scale - 1.0)
        if np.any(l):
            gl = np.abs(l) @ np.sqrt(np.sum(Gc * Gc, axis=0))  # Σ ‖gₖ‖ |lₖ|: scalar, or (m,) per row
            target = target + 100 * np.finfo(float).eps * gl
        tgt, acc = (target, tol_abs) if allin else (target[inside], tol_abs[inside])
        if zon is None:
            # Per row: a few iterations first; rows still open then get the facet margin test
            # (cheap for that subset) and only those not proven outside iterate on.
            f, res, conv, out = newton_rows(g, Ti, l, u, tgt, min(_FIRST_ITER, max_iter), acc, detect_outside=True)
            again = np.flatnonzero(~conv & ~out)
            if again.size:
                rows = inside[again]
                zr = Zonotope(np.take(Gc, rows, axis=2), l, u, a)
                far = (zr.margin(np.take(Tc, rows, axis=1)) > tol_abs[rows]) & zr.full_rank
                out[again[far]] = True
                rest = again[~far]
                if rest.size:
                    f2, res2, conv2, out2 = newton_rows(g.take(rest), np.take(Ti, rest, axis=1), l, u, tgt[rest],
                                                        max_iter, acc[rest], detect_outside=True)
                    f[:, rest], res[rest], conv[rest], out[rest] = f2, res2, conv2, out2
        else:
            f, res, conv, out = newton_rows(g, Ti, l, u, tgt, max_iter, acc)
        if allin:
            F, ok = f, conv
            cert = np.where(conv, res / scale, np.nan)
        else:
            F[:, inside] = f
            cert[inside] = np.where(conv, res / scale[inside], np.nan)
            ok[inside] = conv
        # Rows proven unattainable, or on which Newton did not converge (they may be barely outside).
        outside[inside[~conv]] = True
    cand = np.flatnonzero(outside)
    if cand.size == 0:
        return F, cert, att, ok
    if zon is None:
        z = Zonotope(np.take(Gc, cand, axis=2), l, u, a)
    else:
        z = zon
    usable = np.broadcast_to(z.general & z.full_rank, (cand.size,))
    proj = cand[usable]
    if proj.size == 0:
        return F, cert, att, ok
    if not usable.all():
        z = z.take(np.flatnonzero(usable))
    Tp = np.take(Tc, proj, axis=1)
    Gp = Gc if Gc.ndim == 2 else np.take(Gc, proj, axis=2)
    for top in (3, None):
        # The three most violated facets first; rows they do not certify try every facet.
        Fp, _ = z.project(Tp, top=top)
        viol, unique = certify_unattainable(Gp, Tp, Fp, l, u, a, ftol)
        produced = Gp @ Fp if Gp.ndim == 2 else np.einsum("anm,nm->am", Gp, Fp)
        resid = safe_norm(produced - Tp, axis=0)
        # Accepted: certified, and truly beyond the torque tolerance (else attainable: the reference).
        good = unique & (viol <= THRESHOLDS.kkt) & (resid > tol_abs[proj])
        sel = proj[good]
        F[:, sel] = Fp[:, good]
        cert[sel] = viol[good]
        att[sel] = False
        ok[sel] = True
        if good.all() or top is None:
            break
        rest = np.flatnonzero(~good)
        proj, Tp = proj[rest], np.take(Tp, rest, axis=1)
        Gp = Gp if Gp.ndim == 2 else np.take(Gp, rest, axis=2)
        z = z.take(rest)
    return F, cert, att, ok
