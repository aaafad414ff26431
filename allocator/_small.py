"""The small-problem fast path: one torque at one gaze, in plain Python floats.

For a single request every numpy call costs about a micro-second of fixed overhead, and the batched
engine makes hundreds of them (tables for a shared G, chunk bookkeeping, the vectorised diagnostics).
This module computes the same quantities for one row with scalar arithmetic on the n ≈ 6 muscles:

* G(gaze): the formulas of :mod:`._geometry` (wrap on the muscle's sphere or straight line, the
  moment ``(I × P)·r/|I × P|`` or ``(I × P)/|P − I|``, times λ), mm;
* ``nonnegative_qp`` (backend ``dual_newton``): the dual semi-smooth Newton iteration of
  :mod:`.formulations._qp_dual` — F = clip(W⁻¹Gᵀν, l, u), Newton steps ``−J⁻¹ r`` on the current
  free set with the same start, stopping rule (‖GF − T‖ ≤ tol·‖T‖) and Armijo test;
* ``pseudo_inverse`` without constraint rows: F = G⁺T + (I − G⁺G)ε with G⁺ = Gᵀ(GGᵀ)⁻¹ (switched-off
  muscles: their columns zeroed, exact zeros);
* ``min_activation`` (``enumerate``): supports of ≤ 3 muscles in closed form (the formulas of
  :func:`.formulations.min_activation._small_support`), larger ones by the Newton iteration above on
  the restricted bounds;
* the diagnostics of :func:`.formulations._base.finalise` for one row.

One code path of truth: whenever a row leaves the easy case — the torque is unattainable (the
Newton multiplier separates it), a piece is singular (J rank-deficient), a step fails the Armijo
test, the iteration limit is reached, GGᵀ is ill-conditioned, the options have constraint rows — the
function returns ``None`` and the caller runs the batched engine, which treats that row exactly as it
would in a batch. ``tests/allocator/test_small_path.py`` checks that both paths agree (forces to
1e-12 N, status, every diagnostic) on seeded sets.
"""

from __future__ import annotations

import math
import threading
import time
from itertools import combinations
from typing import Any

import numpy as np

from ._bounds import upper_source
from .formulations._qp_backends import DEFAULT_BACKEND
from ._gaze import MAX_FICK_DEG, listing_rotation_tuple, normalise_gaze
from ._model import EyeModel
from ._problem import TORQUE_LIMIT_NMM
from ._result import AllocationResult
from ._sym3 import cofactors

__all__ = ["allocate_one", "SMALL_STRATEGIES"]

SMALL_STRATEGIES = ("nonnegative_qp", "pseudo_inverse", "min_activation")
_ARMIJO = 1e-4
_MAX_ITER = 40
_FIRST_ITER = 8
_EPS = np.finfo(float).eps

#: Wrap modes whose G this module computes (those of :func:`._geometry.muscle_paths`); a model with
#: another (``opensim_sphere``, :mod:`.._wrap_opensim`) always goes through the batched engine.
SMALL_WRAPS = ("virtual_globe", "globe")


class _Geometry:
    """Plain-float copies of a model's wrap geometry (built once per model object)."""

    __slots__ = ("model", "n", "ins", "pul", "r", "r2", "lam", "left")

    def __init__(self, model: EyeModel):
        self.model = model
        self.n = model.n_muscles
        self.ins = [tuple(map(float, p)) for p in np.asarray(model.wrap_insertion)]
        self.pul = [tuple(map(float, p)) for p in np.asarray(model.pulley)]
        self.r = [float(x) for x in np.asarray(model.wrap_radius)]
        self.r2 = [x * x for x in self.r]
        self.lam = [float(x) for x in np.asarray(model.lam)]
        self.left = model.eye == "left"


_GEO: dict[int, _Geometry] = {}
_GEO_LOCK = threading.Lock()


def _geometry(model: EyeModel) -> _Geometry:
    g = _GEO.get(id(model))
    if g is None or g.model is not model:
        g = _Geometry(model)
        with _GEO_LOCK:
            if len(_GEO) >= 64:
                _GEO.clear()
            _GEO[id(model)] = g
    return g


def _rotation(gaze: dict[str, Any] | None, left: bool) -> tuple[float, ...] | None:
    if gaze is None:
        return (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    if "horizontal_deg" in gaze:
        return listing_rotation_tuple(gaze["horizontal_deg"], gaze["vertical_deg"], left)
    if "matrix" in gaze:
        return tuple(float(x) for row in gaze["matrix"] for x in row)
    return None  # rotation vectors: the batched path (scipy)


def moment_columns(geo: _Geometry, R: tuple[float, ...]) -> tuple[list[float], list[float], list[float]]:
    """G (3, n) as three lists (x, y, z components, mm), the formulas of ``_geometry._moment_core``."""
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = R
    gx, gy, gz = [], [], []
    for (ix, iy, iz), (px, py, pz), r, rr, lam in zip(geo.ins, geo.pul, geo.r, geo.r2, geo.lam):
        x = r0 * ix + r1 * iy + r2 * iz
        y = r3 * ix + r4 * iy + r5 * iz
        z = r6 * ix + r7 * iy + r8 * iz
        cx, cy, cz = y * pz - z * py, z * px - x * pz, x * py - y * px
        cn = math.sqrt(cx * cx + cy * cy + cz * cz)
        if cn <= 0.0:
            f = 0.0
        elif x * px + y * py + z * pz < rr:
            f = r / cn * lam
        else:
            pl = math.sqrt((px - x) ** 2 + (py - y) ** 2 + (pz - z) ** 2)
            f = (1.0 / pl if pl > 0 else 1.0) * lam
        gx.append(cx * f)
        gy.append(cy * f)
        gz.append(cz * f)
    return gx, gy, gz


def _sym(C, rx, ry, rz):
    c00, c01, c02, c11, c12, c22 = C
    return (c00 * rx + c01 * ry + c02 * rz, c01 * rx + c11 * ry + c12 * rz, c02 * rx + c12 * ry + c22 * rz)


def _adj_solve(J, rx, ry, rz):
    """J⁻¹ r for symmetric J given by 6 entries, or None when J fails the engine's determinant test
    (``_qp_dual._solve6``; the batched path then uses the eigen-decomposition)."""
    C, det = cofactors(J)
    t3 = (J[0] + J[3] + J[5]) / 3.0
    if not det > 1e-9 * t3 ** 3:
        return None
    x, y, z = _sym(C, rx, ry, rz)
    return x / det, y / det, z / det


def _direction(J, r, scale):
    """``_qp_dual._direction_from_J`` for one row: (Δ, null-space step taken)."""
    C, det = cofactors(J)
    tr = J[0] + J[3] + J[5]
    t3 = max(tr / 3.0, 1e-300)
    rx, ry, rz = r
    if det > 1e-9 * t3 ** 3:
        x, y, z = _sym(C, rx, ry, rz)
        return (-x / det, -y / det, -z / det), False
    diag = (C[0], C[3], C[5])
    a = max(range(3), key=diag.__getitem__)  # first maximum, as np.argmax
    if diag[a] > 1e-9 * t3 ** 2:
        col = (C[(0, 1, 2)[a]], C[(1, 3, 4)[a]], C[(2, 4, 5)[a]])
        cn = math.sqrt(col[0] ** 2 + col[1] ** 2 + col[2] ** 2)
        e = (col[0] / cn, col[1] / cn, col[2] / cn)
        mu = t3
        Jr = tuple(J[k] + mu * o for k, o in enumerate(
            (e[0] * e[0], e[0] * e[1], e[0] * e[2], e[1] * e[1], e[1] * e[2], e[2] * e[2])))
        C2, det2 = cofactors(Jr)
        er = e[0] * rx + e[1] * ry + e[2] * rz
        ee = (e[0] * er, e[1] * er, e[2] * er)
        q = _sym(C2, rx, ry, rz)
        dj = tuple(-(q[k] / det2 - ee[k] / mu) for k in range(3))
        dn = tuple(-ee[k] * scale for k in range(3))
    else:
        lam = max(tr, 1e-300)
        Jr_ = _sym(J, rx, ry, rz)
        if lam > 1e-12 * 3.0 / scale:
            dj = tuple(-Jr_[k] / lam ** 2 for k in range(3))
            dn = tuple(-(r[k] - Jr_[k] / lam) * scale for k in range(3))
        else:
            dj = (-0.0, -0.0, -0.0)
            dn = tuple(-r[k] * scale for k in range(3))
    if dn[0] ** 2 + dn[1] ** 2 + dn[2] ** 2 > 1e-12 * (dj[0] ** 2 + dj[1] ** 2 + dj[2] ** 2):
        return dn, True
    return dj, False


def _first_breakpoint(z, zd, free, l, u) -> float:
    """``_qp_dual._first_breakpoint`` for one row."""
    t1 = math.inf
    for k in range(len(z)):
        if free[k] or not u[k] > l[k]:
            continue
        if z[k] <= l[k] and zd[k] > 0:
            t = (l[k] - z[k]) / zd[k]
        elif z[k] >= u[k] and zd[k] < 0:
            t = (u[k] - z[k]) / zd[k]
        else:
            continue
        t1 = min(t1, t)
    return t1 * (1.0 + 1e-9) + 1e-300 if math.isfinite(t1) else 1.0


def _exact_step(z, zd, T, d, w, l, u) -> float:
    """``_qp_dual.exact_step`` for one row: argmax over t ≥ 0 of the dual along Δ (φ' piecewise
    linear and non-increasing; walk its 2n breakpoints in order)."""
    s0 = 0.0
    events = []
    for k in range(len(z)):
        if zd[k] == 0:
            continue
        t1, t2 = (l[k] - z[k]) / zd[k], (u[k] - z[k]) / zd[k]
        ta, tb = min(t1, t2), max(t1, t2)
        wz = w[k] * zd[k] * zd[k]
        if ta <= 0 < tb:
            s0 -= wz
        if ta > 0:
            events.append((ta, -wz))
        if tb > 0:
            events.append((tb, wz))
    events.sort(key=lambda e: e[0])
    g = d[0] * T[0] + d[1] * T[1] + d[2] * T[2] - sum(
        w[k] * zd[k] * min(max(z[k], l[k]), u[k]) for k in range(len(z)))
    prev, S = 0.0, s0
    for E, D in events + [(math.inf, 0.0)]:
        L = E - prev
        gain = (-math.inf if S < 0 else math.inf) if math.isinf(L) else S * L
        if g + gain <= 0:
            t = prev + max(g, 0.0) / -S if S < 0 else prev
            return t if math.isfinite(t) and t > 0 else 1e-3
        g, prev, S = g + gain, E, S + D
    t = 2.0 * (events[-1][0] if events else 0.0) + 1.0
    return t if math.isfinite(t) and t > 0 else 1e-3


def _proven_outside(gx, gy, gz, T, l, u, accept: float) -> bool:
    """The zonotope margin test of ``_qp_zonotope.Zonotope.margin`` for one row: T lies more than
    ``accept`` (N·mm) beyond a facet plane of {G F : l ≤ F ≤ u} (normals ±gᵢ × gⱼ), with the varying
    columns spanning R³ (else the margin proves nothing)."""
    n = len(gx)
    var = [k for k in range(n) if u[k] - l[k] > 0]
    cols = [(gx[k], gy[k], gz[k]) for k in range(n)]
    gn = {k: math.sqrt(cols[k][0] ** 2 + cols[k][1] ** 2 + cols[k][2] ** 2) for k in var}
    b0 = [sum(cols[k][a] * l[k] for k in range(n)) for a in range(3)]
    v = (T[0] - b0[0], T[1] - b0[1], T[2] - b0[2])
    h = {k: (cols[k][0] * (u[k] - l[k]), cols[k][1] * (u[k] - l[k]), cols[k][2] * (u[k] - l[k])) for k in var}
    full_rank = False
    best = -math.inf
    for a in range(len(var)):
        i = var[a]
        gi = cols[i]
        for b in range(a + 1, len(var)):
            j = var[b]
            gj = cols[j]
            c = (gi[1] * gj[2] - gi[2] * gj[1], gi[2] * gj[0] - gi[0] * gj[2], gi[0] * gj[1] - gi[1] * gj[0])
            cn = math.sqrt(c[0] ** 2 + c[1] ** 2 + c[2] ** 2)
            pos = neg = 0.0
            for q in var:
                if q == i or q == j:
                    continue
                ch = c[0] * h[q][0] + c[1] * h[q][1] + c[2] * h[q][2]
                if ch > 0:
                    pos += ch
                else:
                    neg -= ch
                if q > j and not full_rank:
                    D = c[0] * cols[q][0] + c[1] * cols[q][1] + c[2] * cols[q][2]
                    tn = gn[i] * gn[j] * gn[q]
                    full_rank = abs(D) / (tn if tn > 0 else 1.0) > 1e-12
            if cn > 0:
                cv = c[0] * v[0] + c[1] * v[1] + c[2] * v[2]
                best = max(best, max(cv - pos, -cv - neg) / cn)
    return full_rank and best > accept


def newton_one(gx, gy, gz, T, w, l, u, target: float, accept: float):
    """The engine's dual Newton iteration (``_qp_dual.newton_rows`` with one G per row) for one row.
    Returns (F list, ‖r‖) when ‖GF − T‖ ≤ ``target`` (N·mm); False when the multiplier proves T
    farther than ``accept`` from the attainable set; None when the row needs the batched engine
    (singular start, iteration limit)."""
    n = len(gx)
    tx, ty, tz = T
    rng = range(n)
    gw = [(gx[k] / w[k], gy[k] / w[k], gz[k] / w[k]) for k in rng]
    # gᵢgᵢᵀ/wᵢ per muscle (6 entries): J of a free set is their sum.
    H = [(a * gx[k], a * gy[k], a * gz[k], b * gy[k], b * gz[k], c * gz[k]) for k, (a, b, c) in zip(rng, gw)]
    lu = list(zip(l, u))
    cols = list(zip(gx, gy, gz))
    nu = _adj_solve(tuple(map(sum, zip(*H))), tx, ty, tz)
    if nu is None:
        return None
    scale = 3.0 / max(sum(h[0] + h[3] + h[5] for h in H), 1e-300)
    tol2 = target * target

    def zof(nx, ny, nz):
        return [a * nx + b * ny + c * nz for a, b, c in gw]

    def state(nx, ny, nz):
        # z = W⁻¹Gᵀν, F = clip(z, l, u), r = G F − T in one pass over the muscles.
        z, F = [], []
        rx, ry, rz = -tx, -ty, -tz
        for (a, b, c), (lo, hi), (cx, cy, cz) in zip(gw, lu, cols):
            zk = a * nx + b * ny + c * nz
            f = lo if zk < lo else (hi if zk > hi else zk)
            z.append(zk)
            F.append(f)
            rx += cx * f
            ry += cy * f
            rz += cz * f
        return z, F, (rx, ry, rz), rx * rx + ry * ry + rz * rz

    def dual(nx, ny, nz, z, F):
        return nx * tx + ny * ty + nz * tz - sum([wk * (zk - 0.5 * f) * f for wk, zk, f in zip(w, z, F)])

    z, F, r, rn2 = state(*nu)
    for it in range(_MAX_ITER + 1):
        if rn2 <= tol2:
            return F, math.sqrt(rn2)
        if it == _FIRST_ITER and _proven_outside(gx, gy, gz, T, l, u, accept):
            return False  # as the engine: rows still open after a few iterations get the margin test
        # One pass: the support h(ν) = Σ wᵢ max(lᵢzᵢ, uᵢzᵢ) of the attainable set (wᵢzᵢ = gᵢ·ν),
        # the free set and its J = Σ_free gᵢgᵢᵀ/wᵢ.
        # (The separation test can only fire for an unattainable torque, so it starts at the second
        # iterate: most attainable rows are solved by the first step.)
        hsum = 0.0
        j0 = j1 = j2 = j3 = j4 = j5 = 0.0
        for zk, (lo, hi), wk, h in zip(z, lu, w, H):
            if it:
                a, b = lo * zk, hi * zk
                hsum += wk * (a if a > b else b)
            if lo < zk < hi:
                j0 += h[0]
                j1 += h[1]
                j2 += h[2]
                j3 += h[3]
                j4 += h[4]
                j5 += h[5]
        if it and nu[0] * tx + nu[1] * ty + nu[2] * tz - hsum > accept * math.sqrt(nu[0] ** 2 + nu[1] ** 2 + nu[2] ** 2):
            return False  # proven unattainable (the engine's lexicographic treatment follows)
        d, sing = _direction((j0, j1, j2, j3, j4, j5), r, scale)
        if sing:
            # Null-space step: the dual rises linearly until a bound muscle reaches its box.
            free = [lo < zk < hi for zk, (lo, hi) in zip(z, lu)]
            t = _first_breakpoint(z, zof(*d), free, l, u)
            nu1 = (nu[0] + t * d[0], nu[1] + t * d[1], nu[2] + t * d[2])
            z1, F1, r1, rn21 = state(*nu1)
        else:
            nu1 = (nu[0] + d[0], nu[1] + d[1], nu[2] + d[2])
            z1, F1, r1, rn21 = state(*nu1)
            if rn21 > tol2:
                d0 = dual(*nu, z, F)
                d1 = dual(*nu1, z1, F1)
                slope = -(r[0] * d[0] + r[1] * d[1] + r[2] * d[2])
                if d1 < d0 + _ARMIJO * slope - 1e-13 * (abs(d0) + 1.0):
                    t = _exact_step(z, zof(*d), T, d, w, l, u)
                    nu1 = (nu[0] + t * d[0], nu[1] + t * d[1], nu[2] + t * d[2])
                    z1, F1, r1, rn21 = state(*nu1)
        nu, z, F, r, rn2 = nu1, z1, F1, r1, rn21
    return None


def _qp_forces(gx, gy, gz, T, res: dict, tol: float):
    """nonnegative_qp for one attainable row: (F, certificate) or None."""
    w, l, u = res["_w"], res["_l"], res["_u"]
    tn = math.sqrt(T[0] ** 2 + T[1] ** 2 + T[2] ** 2)
    scale = 1.0 + tn
    target = tol * tn
    if res["_any_l"]:
        gl = sum(abs(l[k]) * math.sqrt(gx[k] ** 2 + gy[k] ** 2 + gz[k] ** 2) for k in range(len(gx)))
        target += 100 * _EPS * gl
    out = newton_one(gx, gy, gz, T, w, l, u, target, tol * scale)
    if not out:
        return None
    F, rn = out
    return F, rn / scale


def _gram_inverse(cols, on):
    """(cofactors, det) of S = G_on G_onᵀ, or None when S is far from well-conditioned (the
    batched path's SVD then)."""
    a = b = c = d = e = f = 0.0
    for (x, y, z), o in zip(cols, on):
        if o:
            a += x * x
            b += x * y
            c += x * z
            d += y * y
            e += y * z
            f += z * z
    C, det = cofactors((a, b, c, d, e, f))
    # A stricter test than the batched one (1e-3): the normal equations then lose < 1e-14 relative.
    if not det > 1e-2 * max((a + d + f) / 3.0, 1e-300) ** 3:
        return None
    return C, det


def _pinv_apply(cols, on, inv, tx, ty, tz):
    """G_on⁺ t = G_onᵀ (G_on G_onᵀ)⁻¹ t, switched-off columns exactly zero."""
    C, det = inv
    yx, yy, yz = _sym(C, tx, ty, tz)
    yx, yy, yz = yx / det, yy / det, yz / det
    return [(x * yx + y * yy + z * yz) if o else 0.0 for (x, y, z), o in zip(cols, on)]


def _pinv_forces(gx, gy, gz, T, res: dict):
    n = len(gx)
    on = res["_on"]
    cols = list(zip(gx, gy, gz))
    inv = _gram_inverse(cols, on)
    if inv is None:
        return None
    F = _pinv_apply(cols, on, inv, *T)
    eps = res["_eps"]
    if any(eps):
        e_on = [eps[k] if on[k] else 0.0 for k in range(n)]
        ge = [sum(cols[k][a] * e_on[k] for k in range(n)) for a in range(3)]
        back = _pinv_apply(cols, on, inv, *ge)
        F = [(F[k] + e_on[k] - back[k]) if on[k] else 0.0 for k in range(n)]
    return F


def _pinv_status(T, F, produced, res, tol) -> str:
    resid = math.sqrt((T[0] - produced[0]) ** 2 + (T[1] - produced[1]) ** 2 + (T[2] - produced[2]) ** 2)
    scale = 1.0 + math.sqrt(T[0] ** 2 + T[1] ** 2 + T[2] ** 2)
    if any(f < -tol for f in F):
        return "negative_tension"
    if resid > tol * scale:
        return "unattainable"
    if any(f > hi + tol for f, hi in zip(F, res["_u"])):
        return "above_maximum"
    return "optimal"


def _dot3(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


class _Supports:
    """Closed-form least squares on supports of ≤ 3 muscles for one row — the formulas of
    ``min_activation._small_support`` with the pair products (Gram entries, cross products) computed
    once for all supports."""

    def __init__(self, cols):
        n = len(cols)
        self.cols = cols
        self.gram = [[_dot3(cols[i], cols[j]) for j in range(n)] for i in range(n)]
        self.norm = [math.sqrt(self.gram[i][i]) for i in range(n)]
        self.crs = {(i, j): _cross(cols[i], cols[j]) for i in range(n) for j in range(i + 1, n)}

    def solve(self, S, rhs):
        """(x, unique) for the sorted support S and right-hand side rhs (N·mm)."""
        cols, gram = self.cols, self.gram
        k = len(S)
        if k == 1:
            (i,) = S
            diag = gram[i][i]
            unique = diag > 0
            return [_dot3(cols[i], rhs) / (diag if unique else 1.0)], unique
        if k == 2:
            i, j = S
            g00, g01, g11 = gram[i][i], gram[i][j], gram[j][j]
            b0, b1 = _dot3(cols[i], rhs), _dot3(cols[j], rhs)
            det = g00 * g11 - g01 * g01
            unique = det > 1e-20 * (g00 + g11) ** 2
            inv = 1.0 / (det if unique else 1.0)
            return [(g11 * b0 - g01 * b1) * inv, (g00 * b1 - g01 * b0) * inv], unique
        i, j, q = S
        x12, x01 = self.crs[(j, q)], self.crs[(i, j)]
        x20 = tuple(-c for c in self.crs[(i, q)])
        det = _dot3(cols[i], x12)
        unique = abs(det) > 1e-10 * self.norm[i] * self.norm[j] * self.norm[q]
        inv = 1.0 / (det if unique else 1.0)
        return [_dot3(x12, rhs) * inv, _dot3(x20, rhs) * inv, _dot3(x01, rhs) * inv], unique


def _min_activation(gx, gy, gz, T, res: dict, tol: float, muscles):
    """``min_activation._enumerate`` for one attainable row: (F, attainable, minimal sets) or None."""
    n = len(gx)
    w, l, u = res["_w"], res["_l"], res["_u"]
    full = _qp_forces(gx, gy, gz, T, res, tol)
    if full is None:
        return None  # unattainable (least-residual target) or hard: the batched path
    target = T
    mandatory = tuple(i for i in range(n) if l[i] > tol)
    optional = [i for i in range(n) if i not in mandatory]
    tn = math.sqrt(_dot3(target, target))
    tol_abs = tol * (1.0 + tn)
    best_F, best_obj, sets = None, math.inf, []
    cols = list(zip(gx, gy, gz))
    sup = _Supports(cols)
    any_l = res["_any_l"]
    b0 = [sum(cols[i][a] * l[i] for i in range(n)) for a in range(3)] if any_l else [0.0, 0.0, 0.0]
    for extra in range(len(optional) + 1):
        for combo in combinations(optional, extra):
            S = tuple(sorted(mandatory + combo))
            if len(S) <= 3:
                # F = l outside S, F_S the least-squares solution of G_S F_S = target − G l (outside S).
                if any_l:
                    rhs = [target[a] - b0[a] + sum(cols[i][a] * l[i] for i in S) for a in range(3)]
                else:
                    rhs = target
                p = [b0[a] - sum(cols[i][a] * l[i] for i in S) for a in range(3)] if any_l else [0.0, 0.0, 0.0]
                F = list(l)
                if S:
                    x, unique = sup.solve(S, rhs)
                    if not unique:
                        return None  # dependent columns: the engine on the restricted problem
                    for xi, i in zip(x, S):
                        F[i] = xi
                        c = cols[i]
                        p[0] += c[0] * xi
                        p[1] += c[1] * xi
                        p[2] += c[2] * xi
                resid = math.sqrt((p[0] - target[0]) ** 2 + (p[1] - target[1]) ** 2 + (p[2] - target[2]) ** 2)
                # Outside S, F = l = the restricted upper bound: within the bounds by construction.
                ok = resid <= tol_abs and all(l[i] - tol <= F[i] <= u[i] + tol for i in S)
                if not ok:
                    continue
                for i in S:
                    F[i] = min(max(F[i], l[i]), u[i])
            else:
                # The engine on the restricted bounds (target tol·‖T‖ as in the batched engine).
                ur = list(l)
                for i in S:
                    ur[i] = u[i]
                tgt = tol * tn
                if any_l:
                    tgt += 100 * _EPS * sum(abs(l[k]) * sup.norm[k] for k in range(n))
                out = newton_one(gx, gy, gz, target, w, l, ur, tgt, tol_abs)
                if out is None:
                    return None
                if out is False:
                    continue  # proven unattainable on this support (the engine certifies the same)
                F = out[0]
            obj = sum(F[i] * w[i] * F[i] for i in range(n))
            if obj < best_obj:
                best_obj, best_F = obj, F
            sets.append(tuple(muscles[i] for i in S))
        if best_F is not None:
            return best_F, True, sets
    return None


def _result(strategy, model, geo, gaze, cols, T, F, status, backend, certificate, tol, res, elapsed,
            minimal_sets=None) -> AllocationResult:
    """The diagnostics of ``_base.finalise`` for one row (``status`` None: pseudo_inverse's rule)."""
    names = model.muscles
    lower, upper, w = res["_l"], res["_u"], res["_w"]
    px = py = pz = gross = obj = 0.0
    a = b = c = d = e = g = 0.0  # G Gᵀ, for the null-space projector
    for (x, y, z), f, wk in zip(cols, F, w):
        px += x * f
        py += y * f
        pz += z * f
        gross += abs(f) * math.sqrt(x * x + y * y + z * z)
        obj += wk * f * f
        a += x * x
        b += x * y
        c += x * z
        d += y * y
        e += y * z
        g += z * z
    if status is None:
        status = _pinv_status(T, F, (px, py, pz), res, tol)
    rx, ry, rz = T[0] - px, T[1] - py, T[2] - pz
    co = max(gross - math.sqrt(px * px + py * py + pz * pz), 0.0)
    C = (d * g - e * e, c * e - b * g, b * e - c * d, a * g - c * c, b * c - a * e, a * d - b * b)
    det = a * C[0] + b * C[1] + c * C[2]
    if det > 1e-2 * max((a + d + g) / 3.0, 1e-300) ** 3:  # the test of _gram_inverse
        yx, yy, yz = _sym(C, px, py, pz)
        yx, yy, yz = yx / det, yy / det, yz / det
        null = [f - (x * yx + y * yy + z * yz) for (x, y, z), f in zip(cols, F)]
    else:
        null = (np.asarray(F) - np.linalg.pinv(np.array(cols).T) @ np.array([px, py, pz])).tolist()
    bound = {}
    active, negative = [], []
    for name, f, lo, hi in zip(names, F, lower, upper):
        # The last matching rule of _base._bound_codes wins: above, below, at upper, at lower, free.
        if f > hi + tol:
            bound[name] = "above_upper"
        elif f < lo - tol:
            bound[name] = "below_lower"
        elif abs(f - hi) <= tol:
            bound[name] = "upper"
        elif abs(f - lo) <= tol:
            bound[name] = "lower"
        else:
            bound[name] = "free"
        if f > tol:
            active.append(name)
        elif f < -tol:
            negative.append(name)
    # Two read-only blocks, the per-muscle and the per-axis arrays as their rows (two allocations).
    per_muscle = np.array([F, [f * lam for f, lam in zip(F, geo.lam)], null])
    per_axis = np.array([T, (px, py, pz), (rx, ry, rz)])
    per_muscle.setflags(write=False)
    per_axis.setflags(write=False)
    return AllocationResult._trusted(
        muscles=names,
        forces=per_muscle[0],
        tensions=per_muscle[1],
        torque=per_axis[0],
        produced_torque=per_axis[1],
        residual=per_axis[2],
        residual_norm=math.sqrt(rx * rx + ry * ry + rz * rz),
        status=status,
        active=tuple(active),
        negative=tuple(negative),
        bound=bound,
        null_space_forces=per_muscle[2],
        internal_load=math.sqrt(sum([x * x for x in null])),
        co_contraction=co,
        co_contraction_index=co / gross if gross > 0 else 0.0,
        objective=obj,
        certificate=certificate,
        backend=backend,
        strategy=strategy.name,
        options=dict(strategy.options),
        model=model.name,
        eye=model.eye,
        wrap=model.wrap,
        gaze=gaze,
        tolerance=tol,
        solve_time_s=elapsed,
        switched_off=(),
        minimal_sets=minimal_sets,
        upper=_upper_array(res),
        upper_source=_upper_source(strategy, model, res),
    )


def _upper_array(res: dict[str, Any]) -> np.ndarray:
    """The resolved upper bounds (n,) N as a read-only array, made once per cached resolution."""
    u = res.get("_u_array")
    if u is None:
        u = np.array(res["_u"], dtype=float)
        u.setflags(write=False)
        res["_u_array"] = u  # idempotent: every thread would store the same value
    return u


def _upper_source(strategy: Any, model: Any, res: dict[str, Any]) -> str:
    src = res.get("_upper_source")
    if src is None:
        src = res["_upper_source"] = upper_source(strategy.options, model)
    return src


def parse_torque(torque: Any) -> tuple[float, float, float] | None:
    """A plain [x, y, z] of finite numbers as floats; None for anything else (the full validation)."""
    if type(torque) not in (list, tuple) or len(torque) != 3:
        if isinstance(torque, np.ndarray) and torque.shape == (3,) and torque.dtype.kind in "fi":
            torque = torque.tolist()
        else:
            return None
    out = []
    for v in torque:
        if isinstance(v, bool) or not isinstance(v, (float, int)):
            return None
        f = float(v)
        if not math.isfinite(f) or abs(f) > TORQUE_LIMIT_NMM:
            return None
        out.append(f)
    return out[0], out[1], out[2]


def parse_gaze(gaze: Any) -> dict[str, Any] | None | bool:
    """The canonical form of :func:`normalise_gaze` for the common cases, without numpy; ``False``
    when the full validation should run (it also raises the errors)."""
    if gaze is None:
        return None
    if type(gaze) is dict and len(gaze) <= 2 and gaze.keys() <= {"horizontal_deg", "vertical_deg"} and gaze:
        h, v = gaze.get("horizontal_deg", 0.0), gaze.get("vertical_deg", 0.0)
        if (isinstance(h, (float, int)) and isinstance(v, (float, int)) and not isinstance(h, bool)
                and not isinstance(v, bool)):
            h, v = float(h), float(v)
            if abs(h) <= MAX_FICK_DEG and abs(v) <= MAX_FICK_DEG:  # NaN fails both: full validation
                return {"horizontal_deg": h, "vertical_deg": v}
        return False
    if hasattr(gaze, "to_dict") or isinstance(gaze, dict):
        try:
            return normalise_gaze(gaze)
        except Exception:  # noqa: BLE001 - the full path raises the typed error
            return False
    return False


def allocate_one(strategy, resolved: dict, model: EyeModel, T: tuple[float, float, float], gaze) -> AllocationResult | None:
    """One request through the fast path, or None when the batched engine must answer it."""
    if model.wrap not in SMALL_WRAPS:  # its G formulas are those of muscle_paths, not of other wrap modes
        return None
    geo = _geometry(model)
    R = _rotation(gaze, geo.left)
    if R is None:
        return None
    tol = resolved["_tol"]
    t0 = time.perf_counter()
    gx, gy, gz = moment_columns(geo, R)
    name = strategy.name
    minimal_sets = None
    if name == "nonnegative_qp":
        if resolved["backend"] != DEFAULT_BACKEND:
            return None
        out = _qp_forces(gx, gy, gz, T, resolved, tol)
        if out is None:
            return None
        F, cert = out
        status, backend = "optimal", DEFAULT_BACKEND
    elif name == "pseudo_inverse":
        if resolved["A"].shape[0] or resolved["redistribute"]:
            return None
        F = _pinv_forces(gx, gy, gz, T, resolved)
        if F is None:
            return None
        status, backend, cert = None, "numpy_pinv", math.nan
    elif name == "min_activation":
        if resolved["method"] != "enumerate":
            return None
        out = _min_activation(gx, gy, gz, T, resolved, tol, model.muscles)
        if out is None:
            return None
        F, _, sets = out
        status, backend, cert = "optimal", "min_activation:enumerate", math.nan
        minimal_sets = sets if resolved["all_sets"] else None
    else:
        return None
    elapsed = time.perf_counter() - t0
    return _result(strategy, model, geo, gaze, list(zip(gx, gy, gz)), T, F, status, backend, cert, tol, resolved,
                   elapsed, minimal_sets)


def scalar_options(resolved: dict[str, Any], tol: float) -> dict[str, Any]:
    """The resolved arrays as plain floats for this module (stored next to them in the cache)."""
    out = dict(resolved)
    out["_tol"] = tol
    for key, src in (("_w", "weights"), ("_l", "lower"), ("_u", "upper")):
        out[key] = [float(x) for x in np.asarray(resolved[src])]
    out["_any_l"] = any(out["_l"])
    if "off" in resolved:
        out["_on"] = [not x for x in resolved["off"]]
        out["_eps"] = [float(x) for x in resolved["epsilon"]]
    return out
