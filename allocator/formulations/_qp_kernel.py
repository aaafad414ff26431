"""Compiled row kernel of the ``dual_newton`` engine: the dual semi-smooth Newton method of
:mod:`._qp_dual` for one row at a time, in one compiled pass over the rows (numba).

    minimise ½ Σ wᵢ Fᵢ² + Σ cᵢ Fᵢ   subject to  G F = T,  l ≤ F ≤ u
    (per row; G (3, n), mm; T N·mm; F N; w 1/N²; c 1/N; l, u and c shared or one per row)

Per row, with z = W⁻¹(Gᵀν − c) and F(ν) = clip(z, l, u) (stationarity W F + c − Gᵀν − μ = 0, dual
feasibility and complementarity hold by construction; what is solved is r(ν) = G F(ν) − T = 0):

* start ν₀ = (G W⁻¹ Gᵀ)⁻¹ (T + G W⁻¹ c) (the unconstrained optimum's multiplier), or a caller's ν
  (:func:`qp_row`'s warm start);
* on the current free set S = {i : lᵢ < zᵢ < uᵢ}, the Newton step Δ = −J⁻¹ r with
  J = Σ_{i∈S} gᵢgᵢᵀ/wᵢ in closed form (3×3 adjugate, :mod:`allocator._sym3`'s formula), which lands
  exactly on the piece's solution;
* on a rank-deficient piece (J singular, relative determinant ≤ 1e-9) the closed forms of
  :func:`._qp_dual._direction_from_J` per row: a null-space step to the first breakpoint where r has a
  part in null(J), else −J⁺r;
* a step that does not reach the torque target must raise the dual d(ν) = ν·T − Σ wᵢ(zᵢ − ½Fᵢ)Fᵢ by
  the Armijo fraction; one that does not gets the exact line search along Δ (d is a concave piecewise
  quadratic in t with at most 2n breakpoints, maximised exactly: :func:`_exact_step`, the per-row
  form of :func:`._qp_dual.exact_step`);
* with ``detect_outside`` a multiplier that separates T from the attainable set
  (ν·T − Σ max(lᵢ gᵢ·ν, uᵢ gᵢ·ν) > accept·‖ν‖) stops the row as proven unattainable, and so does the
  facet margin of the attainable zonotope (:func:`_margin_outside`) for rows still open after
  eight iterations.

What the kernel does not treat it hands back (code ``GAVE_UP``) for the vectorised engine of
:mod:`._qp_dual`: a singular start matrix G W⁻¹ Gᵀ, rows still open at the iteration limit.
So every row the kernel answers is the exact solution of its free set, certified by ‖r‖ ≤ target,
and the others are answered by the one vectorised path.

The kernel runs without the GIL (chunks may run on threads), allocates nothing (its callers pass the
outputs and a scratch array) and is compiled once per machine and cached (options:
:data:`allocator._compiled.JIT`; ``NUMBA_CACHE_DIR`` moves the cache, e.g. in a read-only install).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._compiled import INLINE, JIT, component_major, readonly
from .._sym3 import cofactors

__all__ = ["newton_kernel", "newton_one", "qp_row", "row_work_size", "CONVERGED", "OUTSIDE", "GAVE_UP"]

#: Row codes returned by :func:`newton_kernel`.
CONVERGED, OUTSIDE, GAVE_UP = 0, 1, 2
_ARMIJO = 1e-4
#: Iterations before an open row gets the facet margin test (``_qp_engine._FIRST_ITER``).
_FIRST_ITER = 8
#: Relative determinant below which a piece's J counts as singular (``_qp_dual._direction_from_J``).
_DET_REL = 1e-9

#: The adjugate and determinant of a symmetric 3×3 matrix: :func:`allocator._sym3.cofactors` itself,
#: compiled (the one formula of the engine, the fast path and the kernels).
_cofactors = njit(**INLINE)(cofactors)


@njit(**JIT)
def _sym_solve(j00, j01, j02, j11, j12, j22, rx, ry, rz):
    """J⁻¹ r for symmetric J (6 entries) by the adjugate; ok False when J fails the determinant test."""
    (c00, c01, c02, c11, c12, c22), det = _cofactors((j00, j01, j02, j11, j12, j22))
    t3 = max((j00 + j11 + j22) / 3.0, 1e-300)
    if not det > _DET_REL * t3 * t3 * t3:
        return 0.0, 0.0, 0.0, False
    return ((c00 * rx + c01 * ry + c02 * rz) / det, (c01 * rx + c11 * ry + c12 * rz) / det,
            (c02 * rx + c12 * ry + c22 * rz) / det, True)


@njit(**INLINE)
def _gram(G, gk, iw, l, u, z, free_only):
    """J = Σᵢ gᵢgᵢᵀ/wᵢ (6 entries) over every muscle, or with ``free_only`` over the free set
    {i : lᵢ < zᵢ < uᵢ} (branch-free: the free set changes from row to row, a branch would be
    mispredicted)."""
    j00 = j01 = j02 = j11 = j12 = j22 = 0.0
    for i in range(iw.size):
        wi = iw[i] * ((l[i] < z[i]) & (z[i] < u[i])) if free_only else iw[i]
        a, b, c = G[0, i, gk], G[1, i, gk], G[2, i, gk]
        j00 += a * a * wi
        j01 += a * b * wi
        j02 += a * c * wi
        j11 += b * b * wi
        j12 += b * c * wi
        j22 += c * c * wi
    return j00, j01, j02, j11, j12, j22


@njit(**INLINE)
def _state(G, gk, nx, ny, nz, T, iw, l, u, c, z, F):
    """z = W⁻¹(Gᵀν − c), F = clip(z, l, u) into z, F (iw = 1/w; G[:, :, gk] is the row's G; c the
    linear term); returns r = G F − T and ‖r‖²."""
    rx, ry, rz = -T[0], -T[1], -T[2]
    for i in range(iw.size):
        gx, gy, gz = G[0, i, gk], G[1, i, gk], G[2, i, gk]
        zi = (gx * nx + gy * ny + gz * nz - c[i]) * iw[i]
        fi = min(max(zi, l[i]), u[i])
        z[i] = zi
        F[i] = fi
        rx += gx * fi
        ry += gy * fi
        rz += gz * fi
    return rx, ry, rz, rx * rx + ry * ry + rz * rz


@njit(**INLINE)
def _dual(nx, ny, nz, T, w, z, F):
    """d(ν) = ν·T − Σ wᵢ (zᵢ − ½Fᵢ) Fᵢ (= ν·T + Σ min over the box of ½wᵢFᵢ² + (cᵢ − gᵢ·ν)Fᵢ, with
    z = W⁻¹(Gᵀν − c): the linear term enters through z only)."""
    s = nx * T[0] + ny * T[1] + nz * T[2]
    for i in range(w.size):
        s -= w[i] * (z[i] - 0.5 * F[i]) * F[i]
    return s


@njit(**INLINE)
def _exact_step(G, gk, z, dx, dy, dz, T, w, l, u, ev, dv):
    """argmax over t ≥ 0 of d(ν + tΔ): φ'(t) = Δ·T − Σ wᵢ zdᵢ clip(zᵢ + t zdᵢ, lᵢ, uᵢ) is
    non-increasing and piecewise linear; walk its segments in event order to the root.
    ``ev``, ``dv`` (2n,) are scratch."""
    n = w.size
    g0 = dx * T[0] + dy * T[1] + dz * T[2]
    s0 = curv = 0.0
    k = 0
    for i in range(n):
        zd = (G[0, i, gk] * dx + G[1, i, gk] * dy + G[2, i, gk] * dz) / w[i]
        g0 -= w[i] * zd * min(max(z[i], l[i]), u[i])
        if zd == 0.0:
            continue
        t1, t2 = (l[i] - z[i]) / zd, (u[i] - z[i]) / zd
        ta, tb = min(t1, t2), max(t1, t2)
        wz2 = w[i] * zd * zd
        curv += wz2
        if ta <= 0.0 < tb:
            s0 -= wz2
        if ta > 0.0 and ta < np.inf:
            ev[k], dv[k] = ta, -wz2
            k += 1
        if tb > 0.0 and tb < np.inf:
            ev[k], dv[k] = tb, wz2
            k += 1
    # insertion sort of the k ≤ 2n events (n ≈ 6)
    for a in range(1, k):
        e, d = ev[a], dv[a]
        b = a - 1
        while b >= 0 and ev[b] > e:
            ev[b + 1], dv[b + 1] = ev[b], dv[b]
            b -= 1
        ev[b + 1], dv[b + 1] = e, d
    # A slope within round-off of zero counts as zero (the last segment's is zero exactly when every
    # muscle has reached a bound: the dual is then unbounded along Δ, not maximised far away).
    flat = 1e-12 * (abs(s0) + 2.0 * curv)
    prev, S, gs = 0.0, s0, g0
    for j in range(k + 1):
        neg = S < -flat
        if j < k:
            gain = S * (ev[j] - prev)
        else:
            gain = -np.inf if neg else np.inf
        if gs + gain <= 0.0:
            t = prev + max(gs, 0.0) / -S if neg else prev
            return t if (math.isfinite(t) and t > 0.0) else 1e-3
        if j < k:
            gs += gain
            prev = ev[j]
            S += dv[j]
    # φ' stays positive: the dual rises without bound along Δ (T outside the attainable set).
    t = 2.0 * prev + 1.0
    return t if (math.isfinite(t) and t > 0.0) else 1e-3


@njit(**JIT)
def _direction(j00, j01, j02, j11, j12, j22, rx, ry, rz, scale):
    """``_qp_dual._direction_from_J`` for one row: the Newton direction −J⁺r, or the null-space
    direction −c·P_null r (c = ``scale``) where J is singular and r has a part in null(J).
    Closed forms: rank 3 — adj(J)/det; rank 2 — the null vector e from adj(J) = λ₁λ₂ e eᵀ and
    J⁺ = (J + μ e eᵀ)⁻¹ − e eᵀ/μ; rank 1 — J⁺ = J/λ²; rank 0 — J⁺ = 0, P_null = I.
    Returns (Δ, null-space step taken)."""
    (c00, c01, c02, c11, c12, c22), det = _cofactors((j00, j01, j02, j11, j12, j22))
    tr = j00 + j11 + j22
    t3 = max(tr / 3.0, 1e-300)
    if det > _DET_REL * t3 * t3 * t3:
        return (-(c00 * rx + c01 * ry + c02 * rz) / det, -(c01 * rx + c11 * ry + c12 * rz) / det,
                -(c02 * rx + c12 * ry + c22 * rz) / det, False)
    # the largest diagonal cofactor's column of adj(J) (first one on ties, as np.argmax)
    if c00 >= c11 and c00 >= c22:
        cmax, ex, ey, ez = c00, c00, c01, c02
    elif c11 >= c22:
        cmax, ex, ey, ez = c11, c01, c11, c12
    else:
        cmax, ex, ey, ez = c22, c02, c12, c22
    if cmax > _DET_REL * t3 * t3:  # rank 2
        en = math.sqrt(ex * ex + ey * ey + ez * ez)
        ex, ey, ez = ex / en, ey / en, ez / en
        mu = t3
        er = ex * rx + ey * ry + ez * rz
        qx, qy, qz, _ = _sym_solve_any(j00 + mu * ex * ex, j01 + mu * ex * ey, j02 + mu * ex * ez,
                                       j11 + mu * ey * ey, j12 + mu * ey * ez, j22 + mu * ez * ez, rx, ry, rz)
        djx, djy, djz = -(qx - ex * er / mu), -(qy - ey * er / mu), -(qz - ez * er / mu)
        dnx, dny, dnz = -ex * er * scale, -ey * er * scale, -ez * er * scale
    else:
        lam = max(tr, 1e-300)
        Jx = j00 * rx + j01 * ry + j02 * rz
        Jy = j01 * rx + j11 * ry + j12 * rz
        Jz = j02 * rx + j12 * ry + j22 * rz
        if lam > 1e-12 * 3.0 / scale:  # rank 1 unless J is negligible next to G W⁻¹ Gᵀ
            djx, djy, djz = -Jx / (lam * lam), -Jy / (lam * lam), -Jz / (lam * lam)
            dnx, dny, dnz = -(rx - Jx / lam) * scale, -(ry - Jy / lam) * scale, -(rz - Jz / lam) * scale
        else:
            djx = djy = djz = 0.0
            dnx, dny, dnz = -rx * scale, -ry * scale, -rz * scale
    if dnx * dnx + dny * dny + dnz * dnz > 1e-12 * (djx * djx + djy * djy + djz * djz):
        return dnx, dny, dnz, True
    return djx, djy, djz, False


@njit(**JIT)
def _sym_solve_any(j00, j01, j02, j11, j12, j22, rx, ry, rz):
    """J⁻¹ r by the adjugate with no conditioning test (J + μeeᵀ of a rank-2 J is regular)."""
    (c00, c01, c02, c11, c12, c22), det = _cofactors((j00, j01, j02, j11, j12, j22))
    return ((c00 * rx + c01 * ry + c02 * rz) / det, (c01 * rx + c11 * ry + c12 * rz) / det,
            (c02 * rx + c12 * ry + c22 * rz) / det, True)


@njit(**INLINE)
def _first_breakpoint(G, gk, z, dx, dy, dz, w, l, u):
    """Smallest t > 0 at which a muscle outside its box reaches it moving along W⁻¹GᵀΔ (a little past
    it, so that muscle is free at the next iterate); 1 when there is none."""
    t1 = np.inf
    for i in range(w.size):
        if l[i] < z[i] < u[i] or not u[i] > l[i]:
            continue
        zd = (G[0, i, gk] * dx + G[1, i, gk] * dy + G[2, i, gk] * dz) / w[i]
        if z[i] <= l[i] and zd > 0.0:
            t1 = min(t1, (l[i] - z[i]) / zd)
        elif z[i] >= u[i] and zd < 0.0:
            t1 = min(t1, (u[i] - z[i]) / zd)
    return t1 * (1.0 + 1e-9) + 1e-300 if math.isfinite(t1) else 1.0


@njit(**INLINE)
def _margin_outside(G, gk, T, l, u, accept):
    """The facet margin test of :meth:`._qp_zonotope.Zonotope.margin` for one row: T lies more than
    ``accept`` (N·mm) beyond a facet plane of {G F : l ≤ F ≤ u} (normals ±gᵢ × gⱼ of the varying
    columns), and those columns span R³ (else the margin proves nothing)."""
    n = l.size
    vx, vy, vz = T[0], T[1], T[2]
    for k in range(n):
        vx -= G[0, k, gk] * l[k]
        vy -= G[1, k, gk] * l[k]
        vz -= G[2, k, gk] * l[k]
    full_rank = False
    best = -np.inf
    for i in range(n):
        if not u[i] - l[i] > 0:
            continue
        ax, ay, az = G[0, i, gk], G[1, i, gk], G[2, i, gk]
        an = math.sqrt(ax * ax + ay * ay + az * az)
        for j in range(i + 1, n):
            if not u[j] - l[j] > 0:
                continue
            bx, by, bz = G[0, j, gk], G[1, j, gk], G[2, j, gk]
            bn = math.sqrt(bx * bx + by * by + bz * bz)
            cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
            cn = math.sqrt(cx * cx + cy * cy + cz * cz)
            pos = neg = 0.0
            for q in range(n):
                if q == i or q == j or not u[q] - l[q] > 0:
                    continue
                qx, qy, qz = G[0, q, gk], G[1, q, gk], G[2, q, gk]
                span = u[q] - l[q]
                ch = (cx * qx + cy * qy + cz * qz) * span
                if ch > 0:
                    pos += ch
                else:
                    neg -= ch
                if q > j and not full_rank:
                    tn = an * bn * math.sqrt(qx * qx + qy * qy + qz * qz)
                    full_rank = abs(cx * qx + cy * qy + cz * qz) / (tn if tn > 0 else 1.0) > 1e-12
            if cn > 0:
                cv = cx * vx + cy * vy + cz * vz
                best = max(best, max(cv - pos, -cv - neg) / cn)
    return full_rank and best > accept


@njit(**INLINE)
def _newton_row(G, gk, T, w, iw, l, u, c, target, accept, max_iter, detect_outside, nu, warm, F, z, z1, F1, ev, dv):
    """One row (G[:, :, gk], T (3,), bounds l, u and linear term c (n,)); F (n,) output, nu (3,) the
    multiplier (the start when ``warm``, the final ν on return), z, z1, F1 (n,), ev, dv (2n,)
    scratch. Returns (‖r‖ N·mm, code). Row data are read by index (no array views in the row loop: a
    view made per row costs reference counting that the compiler cannot prune)."""
    n = w.size
    j00, j01, j02, j11, j12, j22 = _gram(G, gk, iw, l, u, z, False)
    scale = 3.0 / max(j00 + j11 + j22, 1e-300)
    if warm:
        nx, ny, nz = nu[0], nu[1], nu[2]
    else:
        # the unconstrained optimum's multiplier: G W⁻¹ (Gᵀν − c) = T
        bx, by, bz = T[0], T[1], T[2]
        for i in range(n):
            if c[i] != 0.0:
                ci = c[i] * iw[i]
                bx += G[0, i, gk] * ci
                by += G[1, i, gk] * ci
                bz += G[2, i, gk] * ci
        nx, ny, nz, ok = _sym_solve(j00, j01, j02, j11, j12, j22, bx, by, bz)
        if not ok:
            return np.nan, GAVE_UP
    rx, ry, rz, rn2 = _state(G, gk, nx, ny, nz, T, iw, l, u, c, z, F)
    tol2 = target * target
    it = 0
    while True:
        nu[0], nu[1], nu[2] = nx, ny, nz
        if rn2 <= tol2:
            return math.sqrt(rn2), CONVERGED
        if detect_outside:
            # ν separates T from {G F : l ≤ F ≤ u} (gᵢ·ν = wᵢzᵢ + cᵢ)
            sep = nx * T[0] + ny * T[1] + nz * T[2]
            for i in range(n):
                gv = w[i] * z[i] + c[i]
                sep -= max(l[i] * gv, u[i] * gv)
            if sep > accept * math.sqrt(nx * nx + ny * ny + nz * nz):
                return math.sqrt(rn2), OUTSIDE
            # Rows still open after a few iterations get the facet margin test (as the vectorised
            # engine does): a torque beyond the attainable set may take many iterations to separate.
            if it == _FIRST_ITER and _margin_outside(G, gk, T, l, u, accept):
                return math.sqrt(rn2), OUTSIDE
        if it >= max_iter:
            res = math.sqrt(rn2)
            return res, (CONVERGED if res <= accept else GAVE_UP)
        it += 1
        j00, j01, j02, j11, j12, j22 = _gram(G, gk, iw, l, u, z, True)
        dx, dy, dz, sing = _direction(j00, j01, j02, j11, j12, j22, rx, ry, rz, scale)
        if sing:
            # The dual rises linearly along Δ until the first bound muscle reaches its box (the free
            # muscles do not move): go exactly there, an ascent step that frees that muscle.
            t = _first_breakpoint(G, gk, z, dx, dy, dz, w, l, u)
            mx, my, mz = nx + t * dx, ny + t * dy, nz + t * dz
            sx, sy, sz, sn2 = _state(G, gk, mx, my, mz, T, iw, l, u, c, z1, F1)
        else:
            mx, my, mz = nx + dx, ny + dy, nz + dz
            sx, sy, sz, sn2 = _state(G, gk, mx, my, mz, T, iw, l, u, c, z1, F1)
            if sn2 > tol2:
                d0 = _dual(nx, ny, nz, T, w, z, F)
                d1 = _dual(mx, my, mz, T, w, z1, F1)
                slope = -(rx * dx + ry * dy + rz * dz)
                if d1 < d0 + _ARMIJO * slope - 1e-13 * (abs(d0) + 1.0):
                    t = _exact_step(G, gk, z, dx, dy, dz, T, w, l, u, ev, dv)
                    mx, my, mz = nx + t * dx, ny + t * dy, nz + t * dz
                    sx, sy, sz, sn2 = _state(G, gk, mx, my, mz, T, iw, l, u, c, z1, F1)
        nx, ny, nz = mx, my, mz
        rx, ry, rz, rn2 = sx, sy, sz, sn2
        for i in range(n):
            z[i] = z1[i]
            F[i] = F1[i]


@njit(**JIT)
def _newton_all(G, T, w, L, U, C, target, accept, max_iter, detect_outside, F, res, code, work):
    """Every row; L, U, C (1 | m, n) bounds and linear term, shared or per row; ``work`` (12n + 6,)
    scratch (the kernel allocates nothing)."""
    shared = G.shape[2] == 1
    n = w.size
    z, z1, F1, Fk, iw = work[0:n], work[n:2 * n], work[2 * n:3 * n], work[3 * n:4 * n], work[4 * n:5 * n]
    ev, dv, Tk = work[5 * n:7 * n], work[7 * n:9 * n], work[9 * n:9 * n + 3]
    lk, uk, ck = work[9 * n + 3:10 * n + 3], work[10 * n + 3:11 * n + 3], work[11 * n + 3:12 * n + 3]
    nu = work[12 * n + 3:12 * n + 6]
    per_l, per_u, per_c = L.shape[0] > 1, U.shape[0] > 1, C.shape[0] > 1
    for i in range(n):
        iw[i] = 1.0 / w[i]
        lk[i], uk[i], ck[i] = L[0, i], U[0, i], C[0, i]
    for k in range(T.shape[0]):
        Tk[0], Tk[1], Tk[2] = T[k, 0], T[k, 1], T[k, 2]
        # per-row data copied into scratch (no per-row views: see _newton_row)
        if per_l:
            for i in range(n):
                lk[i] = L[k, i]
        if per_u:
            for i in range(n):
                uk[i] = U[k, i]
        if per_c:
            for i in range(n):
                ck[i] = C[k, i]
        res[k], code[k] = _newton_row(G, 0 if shared else k, Tk, w, iw, lk, uk, ck, target[k], accept[k], max_iter,
                                      detect_outside, nu, False, Fk, z, z1, F1, ev, dv)
        for i in range(n):
            F[k, i] = Fk[i]


def _rows2(x, n: int) -> np.ndarray:
    """A bound or linear term, (n,) or (m, n), as the kernel's read-only (1 | m, n) array."""
    a = np.asarray(x, dtype=np.float64)
    return readonly(a.reshape(1, n) if a.ndim == 1 else a)


def newton_kernel(G: np.ndarray, T: np.ndarray, w: np.ndarray, l: np.ndarray, u: np.ndarray, target: np.ndarray,
                  accept: np.ndarray, max_iter: int = 40, detect_outside: bool = False, c: np.ndarray | None = None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every row of T (m, 3) N·mm with G (1 | m, 3, n) mm (one shared or one per row), weights w
    (n,) 1/N², bounds l, u (n,) or (m, n) N (shared or per row), linear term c None, (n,) or (m, n)
    1/N (objective ½ FᵀWF + cᵀF); ``target`` (m,) N·mm the torque residual that ends a row,
    ``accept`` (m,) the one accepted at the iteration limit (and the separation margin).

    Returns F (m, n) N, ‖G F − T‖ (m,) N·mm, code (m,) int8 (:data:`CONVERGED`, :data:`OUTSIDE`,
    :data:`GAVE_UP`; forces of the last two are not a solution)."""
    m, n = T.shape[0], w.size
    F = np.empty((m, n))
    res = np.empty(m)
    code = np.empty(m, dtype=np.int8)
    C = _zeros_row(n) if c is None else _rows2(c, n)
    _newton_all(component_major(G), readonly(T), readonly(w), _rows2(l, n), _rows2(u, n), C,
                readonly(np.broadcast_to(target, (m,))), readonly(np.broadcast_to(accept, (m,))), int(max_iter),
                bool(detect_outside), F, res, code, np.empty(12 * n + 6))
    return F, res, code


_ZEROS: dict[int, np.ndarray] = {}


def _zeros_row(n: int) -> np.ndarray:
    """A read-only (1, n) zero linear term, made once per muscle count (the fast path calls often)."""
    z = _ZEROS.get(n)
    if z is None:
        z = _ZEROS[n] = readonly(np.zeros((1, n)))
    return z


def row_work_size(n: int) -> int:
    """Length of the ``work`` array :func:`qp_row` needs for n muscles (8n + 3)."""
    return 8 * n + 3


@njit(**JIT)
def qp_row(G, gk, T, w, l, u, c, target, accept, max_iter, detect_outside, nu, warm, F, work):
    """One row of the bounded QP, callable from other compiled (numba) code in a loop.

        minimise ½ Σ wᵢFᵢ² + Σ cᵢFᵢ   subject to  G F = T,  l ≤ F ≤ u

    Inputs: G (3, n, m) component-major moment arms, mm (``G[a, i, gk]`` is component a of muscle
    i in row gk; :func:`allocator._compiled.component_major` of the engine's (m, 3, n)); ``gk`` the
    row of G; T (3,) N·mm; w (n,) 1/N² (> 0); l, u (n,) N (l ≤ u; l = u pins a muscle); c (n,) 1/N
    (zeros for the plain least-effort objective); ``target`` N·mm the torque residual that ends the
    solve (e.g. tol·‖T‖ plus rounding, :func:`._qp_engine.newton_target`); ``accept`` N·mm the
    residual accepted at the iteration limit and the separation margin (the torque tolerance
    ``torque_rel``·(1 + ‖T‖)); ``max_iter`` (40 in the engine); ``detect_outside`` stop early on a
    proof that T is unattainable.

    Warm start: ``nu`` (3,) is the multiplier ν of G F = T (1/(N·mm)); with ``warm`` True the solve starts from it (e.g. the previous sample's), else from
    the unconstrained optimum; on return it holds the final ν (pass it to the next row).

    Outputs: F (n,) written (N); ``work`` (:func:`row_work_size` (n)) scratch. Returns
    (‖G F − T‖ N·mm, code): :data:`CONVERGED` (F is the exact optimum of its free set, residual ≤
    target, or ≤ accept at the iteration limit), :data:`OUTSIDE` (T proven unattainable: F is not a
    solution; the least-residual problem is the caller's, e.g. :func:`._qp_engine.solve_exact` on
    that row), :data:`GAVE_UP` (singular start or iteration limit: hand the row to the engine)."""
    n = w.size
    z, z1, F1, iw = work[0:n], work[n:2 * n], work[2 * n:3 * n], work[3 * n:4 * n]
    ev, dv = work[4 * n:6 * n], work[6 * n:8 * n]
    for i in range(n):
        iw[i] = 1.0 / w[i]
    return _newton_row(G, gk, T, w, iw, l, u, c, target, accept, max_iter, detect_outside, nu, warm, F, z, z1, F1,
                       ev, dv)


@njit(**JIT)
def _newton_single(G, tx, ty, tz, w, l, u, c, target, accept, max_iter, detect_outside, F, work):
    n = w.size
    T, nu = work[8 * n:8 * n + 3], work[8 * n + 3:8 * n + 6]
    T[0], T[1], T[2] = tx, ty, tz
    return qp_row(G, 0, T, w, l, u, c, target, accept, max_iter, detect_outside, nu, False, F, work[0:8 * n + 3])


def newton_one(G: np.ndarray, T: tuple[float, float, float], w: np.ndarray, l: np.ndarray, u: np.ndarray,
               target: float, accept: float, max_iter: int = 40, detect_outside: bool = True
               ) -> tuple[np.ndarray, float, int]:
    """:func:`newton_kernel` for one row with no conversions (the one-request fast path): G (3, n, 1)
    mm (component-major, :func:`allocator._compiled.component_major`), T (x, y, z) N·mm, w, l, u (n,)
    read-only C-contiguous float64 arrays (:func:`allocator._compiled.readonly`).
    Returns (F (n,) N, ‖r‖ N·mm, code)."""
    n = w.size
    F = np.empty(n)
    res, code = _newton_single(G, T[0], T[1], T[2], w, l, u, _zeros_row(n)[0], target, accept, max_iter,
                               detect_outside, F, np.empty(8 * n + 6))
    return F, res, code
