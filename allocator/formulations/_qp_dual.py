"""Vectorised exact solver for the bounded minimum-effort QP (the project's own ``dual_newton`` backend: a dual
semi-smooth Newton method whose last step is an exact active-set solve; alias ``active_set``).

    minimise ½ Σ wᵢ Fᵢ²   subject to  G F = T,  l ≤ F ≤ u        (per row; G (3, n) shared or per row)

F in N, G in mm (λ-scaled), T in N·mm, weights w in 1/N². The dual in ν ∈ R³ (the multiplier of
G F = T) is concave and piecewise quadratic, ``d(ν) = ν·T − Σᵢ wᵢ (zᵢ − ½Fᵢ) Fᵢ`` with
``z = W⁻¹Gᵀν`` and ``F(ν) = clip(z, l, u)``. That choice of F makes stationarity, dual feasibility and
complementarity hold by construction; what is left is the piecewise-linear equation
``r(ν) = G F(ν) − T = 0`` (``r = −∇d``), solved on all rows at once by a semi-smooth Newton method:

* on the current piece (free set S = {i : lᵢ < zᵢ < uᵢ}) the Newton step ``Δ = −J⁺ r`` with
  ``J = G_S W_S⁻¹ G_Sᵀ`` lands exactly on that piece's solution, so once S is the optimal free set the
  next iterate is exact (the free-set identification is what is iterated);
* when S spans fewer than three torque axes (J singular) and r has a part in null(J), the dual is
  linear along that part (the free muscles do not move) until a bound muscle reaches its box: the
  step goes exactly there (:func:`_first_breakpoint`), which frees that muscle;
* a Newton step that does not land on the solution must increase d enough (Armijo); one that does
  not gets an exact line search (:func:`exact_step`: along a ray d is a concave piecewise quadratic
  in t with at most 2n breakpoints, maximised exactly).

Performance: rows are stored component-major (``(3, m)``, ``(n, m)``, rows last) and processed in
chunks that fit in cache; with one G for all rows the 2ⁿ matrices J⁺ (and the null-space projectors)
are tabulated once and looked up by the free-set bit code, so an iteration is a handful of BLAS calls
and element-wise passes. With one G per row J is formed per row and inverted in closed form (3×3
adjugate; rank-2 and rank-1 pieces by their own closed forms, see :func:`_direction_from_J`).

The certificate of a row is ‖r(ν)‖ (N·mm): with it below the tolerance every KKT condition holds.
Rows that do not reach it (torques outside the attainable set, or iteration limit) are reported
unconverged, for the caller (:mod:`._qp_engine`) to hand to the lexicographic treatment or to the
reference solver.
"""

from __future__ import annotations

import numpy as np

from .._sym3 import cofactors

__all__ = ["newton_rows", "SharedGeometry", "RowGeometry", "exact_step", "CHUNK"]

#: Rows per chunk (measured best on a 2-core machine with 2 MiB L2 per core: larger chunks leave the
#: cache, smaller ones pay numpy's per-call overhead more often).
CHUNK = 16384
_ARMIJO = 1e-4
#: Relative eigenvalue threshold below which J is treated as singular on a piece.
_SING = 1e-12
#: Tabulate J⁺ per free set only up to this many muscles (2ⁿ entries).
_TABLE_MAX_MUSCLES = 10


class SharedGeometry:
    """One G (3, n) for every row; J⁺ and null-space projectors tabulated by free-set code."""

    shared = True

    def __init__(self, G: np.ndarray, w: np.ndarray):
        G = np.ascontiguousarray(G, dtype=float)
        self.G = G
        self.n = G.shape[1]
        self.w = w
        Gw = G / w
        self.GwT = np.ascontiguousarray(Gw.T)  # (n, 3)
        M = Gw @ G.T
        self.scale = 3.0 / max(float(np.trace(M)), 1e-300)
        self.Minv = _pinv3(M[None])[0][0]
        self.table = self.n <= _TABLE_MAX_MUSCLES
        if self.table:
            self.bits = (1 << np.arange(self.n)).astype(np.uint16 if self.n > 8 else np.uint8)
            K, P, sing = _free_set_tables(G, Gw, self.scale)
            self.K, self.P, self.sing = K, P, sing

    def take(self, keep) -> SharedGeometry:
        return self

    def z(self, nu: np.ndarray, cols=None) -> np.ndarray:
        return self.GwT @ nu

    def torque(self, F: np.ndarray) -> np.ndarray:
        return self.G @ F

    def torque_cols(self, F: np.ndarray, cols) -> np.ndarray:
        return self.G @ F

    def start(self, T: np.ndarray) -> np.ndarray:
        return self.Minv @ T

    def direction(self, free: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if not self.table:
            return _direction_from_J(_J_shared(self.GwT, self.G, free), r, self.scale)
        code = self.bits[0] * free[0]
        for i in range(1, self.n):
            code |= self.bits[i] * free[i]
        code = code.astype(np.intp)
        d = _mat3(np.take(self.K, code, axis=0), r)
        sing = self.sing[code]
        if sing.any():
            js = np.flatnonzero(sing)
            dn = _mat3(np.take(self.P, code[js], axis=0), r[:, js])
            big = _dot(dn, dn) > 1e-12 * _dot(d[:, js], d[:, js])
            d[:, js[big]] = dn[:, big]
            sing[js[~big]] = False
        np.negative(d, out=d)
        return d, sing


class RowGeometry:
    """One G per row of a chunk, stored (3, n, m) (rows last: every per-row operation is a contiguous
    vector operation); J is formed per row and inverted in closed form."""

    shared = False

    def __init__(self, G: np.ndarray, w: np.ndarray, *, layout: str = "Nan"):
        # ``layout="Nan"``: G arrives as (m, 3, n) from the problem; "anm": already (3, n, m).
        self.G = np.ascontiguousarray(np.transpose(G, (1, 2, 0))) if layout == "Nan" else G
        self.n = self.G.shape[1]
        self.w = w
        self.Gw = self.G / w[None, :, None]
        self._scale = None

    @property
    def scale(self) -> np.ndarray:
        """3 / trace(G W⁻¹ Gᵀ) per row: the length scale of null-space steps."""
        if self._scale is None:
            self._scale = 3.0 / np.maximum(np.einsum("anm,anm->m", self.Gw, self.G), 1e-300)
        return self._scale

    def take(self, keep: np.ndarray) -> RowGeometry:
        out = object.__new__(RowGeometry)
        out.n, out.w = self.n, self.w
        out.G, out.Gw = np.take(self.G, keep, axis=2), np.take(self.Gw, keep, axis=2)
        out._scale = None if self._scale is None else self._scale[keep]
        return out

    def z(self, nu: np.ndarray, cols=None) -> np.ndarray:
        Gw = self.Gw if cols is None else self.Gw[:, :, cols]
        return Gw[0] * nu[0] + Gw[1] * nu[1] + Gw[2] * nu[2]

    def torque(self, F: np.ndarray) -> np.ndarray:
        return _row_torque(self.G, F)

    def torque_cols(self, F: np.ndarray, cols: np.ndarray) -> np.ndarray:
        return _row_torque(self.G[:, :, cols], F)

    def _J6(self, mask: np.ndarray | None) -> np.ndarray:
        """The six distinct entries of J = Σᵢ maskᵢ gᵢgᵢᵀ/wᵢ per row, (6, m)."""
        Gw = self.Gw if mask is None else self.Gw * mask
        G = self.G
        return np.stack([np.einsum("nm,nm->m", Gw[a], G[b]) for a, b in _AB])

    def start(self, T: np.ndarray) -> np.ndarray:
        return _solve6(self._J6(None), T)

    def direction(self, free: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return _direction_from_J(self._J6(free), r, self.scale)


_AB = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


def _row_torque(G: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Σᵢ G[:, i] Fᵢ per column: G (3, n, m), F (n, m) → (3, m)."""
    out = G[:, 0] * F[0]
    for i in range(1, G.shape[1]):
        out += G[:, i] * F[i]
    return out


# ------------------------------------------------------------------------------------------ helpers
def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Column-wise dot products of (k, m) arrays → (m,)."""
    return np.einsum("am,am->m", a, b)


def _mat3(K: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Per-row 3×3 product: K (m, 9) row-major matrices, r (3, m) → (3, m)."""
    out = np.empty_like(r)
    for a in range(3):
        np.multiply(K[:, 3 * a], r[0], out=out[a])
        out[a] += K[:, 3 * a + 1] * r[1]
        out[a] += K[:, 3 * a + 2] * r[2]
    return out


def _pinv3(J: np.ndarray, scale: np.ndarray | float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pseudo-inverse, scaled null-space projector and singular flag of symmetric PSD J (k, 3, 3)."""
    lam, V = np.linalg.eigh(J)
    top = np.maximum(lam[:, -1:], 1e-300)
    keep = lam > _SING * top
    inv = np.where(keep, 1.0 / np.where(keep, lam, 1.0), 0.0)
    Jp = np.einsum("kab,kb,kcb->kac", V, inv, V)
    null = np.einsum("kab,kb,kcb->kac", V, (~keep).astype(float), V)
    if scale is not None:
        null = null * np.reshape(scale, (-1, 1, 1))
    return Jp, null, ~keep.all(axis=1)


def _free_set_tables(G: np.ndarray, Gw: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """J⁺ (2ⁿ, 9), scaled null projector (2ⁿ, 9) and singular flag (2ⁿ,) for every free set."""
    n = G.shape[1]
    codes = np.arange(2**n)
    S = ((codes[:, None] >> np.arange(n)) & 1).astype(float)  # (2ⁿ, n)
    J = np.einsum("ai,ki,bi->kab", Gw, S, G)
    Jp, null, sing = _pinv3(J, scale)
    return Jp.reshape(-1, 9).copy(), null.reshape(-1, 9).copy(), sing


def _J_shared(GwT: np.ndarray, G: np.ndarray, free: np.ndarray) -> np.ndarray:
    Gw = GwT.T
    H = np.stack([Gw[a] * G[b] for a, b in _AB])  # (6, n)
    return H @ free.astype(float)


def _adjugate6(J6: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cofactors (6, m) and determinant (m,) of symmetric 3×3 matrices given by 6 entries."""
    C, det = cofactors(J6)
    return np.stack(C), det


def _sym_apply(C: np.ndarray, r: np.ndarray) -> np.ndarray:
    c00, c01, c02, c11, c12, c22 = C
    return np.stack([
        c00 * r[0] + c01 * r[1] + c02 * r[2],
        c01 * r[0] + c11 * r[1] + c12 * r[2],
        c02 * r[0] + c12 * r[1] + c22 * r[2],
    ])


def _full3(J6: np.ndarray) -> np.ndarray:
    j00, j01, j02, j11, j12, j22 = J6
    return np.stack([np.stack([j00, j01, j02], -1), np.stack([j01, j11, j12], -1), np.stack([j02, j12, j22], -1)], -2)


def _solve6(J6: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Least-squares solve J ν = T for symmetric PSD J (6, m) (pseudo-inverse where singular)."""
    C, det = _adjugate6(J6)
    tr = J6[0] + J6[3] + J6[5]
    ok = det > 1e-9 * (tr / 3.0) ** 3
    nu = _sym_apply(C, T) / np.where(ok, det, 1.0)
    if not ok.all():
        j = np.flatnonzero(~ok)
        Jp, _, _ = _pinv3(_full3(J6[:, j]))
        nu[:, j] = np.einsum("kab,bk->ak", Jp, T[:, j])
    return nu


def _direction_from_J(J6: np.ndarray, r: np.ndarray, scale) -> tuple[np.ndarray, np.ndarray]:
    """Newton direction −J⁺r, or the null-space direction −c·P_null r where J is singular and r has a
    part in null(J) (see module doc). J (6, m) symmetric PSD, r (3, m); ``scale`` c (m,) or scalar.

    Closed forms (no per-row LAPACK call): rank 3 — J⁻¹ = adj(J)/det; rank 2 — adj(J) = λ₁λ₂ e eᵀ
    gives the null vector e, and J⁺ = (J + μ e eᵀ)⁻¹ − e eᵀ/μ; rank 1 — J = λ v vᵀ, J⁺ = J/λ²;
    rank 0 — J⁺ = 0, P_null = I. Returns (direction (3, m), null-space step taken (m,) bool)."""
    C, det = _adjugate6(J6)
    tr = J6[0] + J6[3] + J6[5]
    t3 = np.maximum(tr / 3.0, 1e-300)
    # A relative determinant test keeps the closed-form inverse to well-conditioned J.
    ok = det > 1e-9 * t3**3
    d = _sym_apply(C, r)
    d /= -np.where(ok, det, 1.0)
    sing = np.zeros(r.shape[1], dtype=bool)
    if not ok.all():
        j = np.flatnonzero(~ok)
        Jj, Cj, rj, tj = J6[:, j], C[:, j], r[:, j], t3[j]
        sc = scale[j] if np.ndim(scale) else scale
        diagC = Cj[[0, 3, 5]]
        a = np.argmax(diagC, axis=0)
        cmax = diagC[a, np.arange(j.size)]
        rank2 = cmax > 1e-9 * tj**2
        dj = np.zeros_like(rj)
        dn = np.zeros_like(rj)
        if rank2.any():
            k = np.flatnonzero(rank2)
            col = _sym_column(Cj[:, k], a[k])
            e = col / np.sqrt(np.sum(col * col, axis=0))
            mu = tj[k]
            Jr = Jj[:, k] + mu * _outer6(e)
            C2, det2 = _adjugate6(Jr)
            ee = e * _dot(e, rj[:, k])
            dj[:, k] = -(_sym_apply(C2, rj[:, k]) / det2 - ee / mu)
            dn[:, k] = -ee * (sc[k] if np.ndim(sc) else sc)
        low = np.flatnonzero(~rank2)
        if low.size:
            lam = np.maximum(tr[j[low]], 1e-300)
            J1 = Jj[:, low]
            Jr_ = _sym_apply(J1, rj[:, low])
            scl = sc[low] if np.ndim(sc) else sc
            # rank 1 unless J is negligible next to the full G W⁻¹ Gᵀ (trace 3 / scale)
            rank1 = lam > 1e-12 * 3.0 / scl
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                dj[:, low] = -np.where(rank1, Jr_ / lam**2, 0.0)
                # P_null r = r − J r / λ (rank 1) or r (rank 0)
                dn[:, low] = -(rj[:, low] - np.where(rank1, Jr_ / lam, 0.0)) * scl
        big = _dot(dn, dn) > 1e-12 * _dot(dj, dj)
        dj[:, big] = dn[:, big]
        d[:, j] = dj
        sing[j[big]] = True
    return d, sing


def _sym_column(C: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Column a (m,) of symmetric matrices given by 6 entries (6, m) → (3, m)."""
    rows = np.array([[0, 1, 2], [1, 3, 4], [2, 4, 5]])[a].T  # (3, m)
    return np.take_along_axis(C, rows, axis=0)


def _outer6(e: np.ndarray) -> np.ndarray:
    """e eᵀ as 6 entries (00, 01, 02, 11, 12, 22)."""
    return np.stack([e[0] * e[0], e[0] * e[1], e[0] * e[2], e[1] * e[1], e[1] * e[2], e[2] * e[2]])


def _dual(nu: np.ndarray, T: np.ndarray, z: np.ndarray, F: np.ndarray, wc: np.ndarray) -> np.ndarray:
    """d(ν) = ν·T − Σ wᵢ (zᵢ − ½Fᵢ) Fᵢ per column."""
    return _dot(nu, T) - _dot(wc * (z - 0.5 * F), F)


def _first_breakpoint(z: np.ndarray, zd: np.ndarray, free: np.ndarray, l: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Smallest t > 0 at which a muscle outside its box (zᵢ ≤ lᵢ or zᵢ ≥ uᵢ) reaches it moving along
    zd (n, m); a little past it, so that muscle is free at the next iterate. No such muscle (the
    dual is unbounded along the ray: T outside the attainable set) → t = 1."""
    lc, uc = l[:, None], u[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where((z <= lc) & (zd > 0), (lc - z) / zd, np.where((z >= uc) & (zd < 0), (uc - z) / zd, np.inf))
    t = np.where(free | ~(uc > lc), np.inf, t)
    t1 = t.min(axis=0)
    return np.where(np.isfinite(t1), t1 * (1.0 + 1e-9) + 1e-300, 1.0)


def exact_step(z: np.ndarray, zd: np.ndarray, T: np.ndarray, d: np.ndarray, w: np.ndarray, l: np.ndarray,
               u: np.ndarray) -> np.ndarray:
    """argmax over t ≥ 0 of d(ν + t Δ) for each column (z = W⁻¹Gᵀν, zd = W⁻¹GᵀΔ (n, m); T, Δ (3, m)).

    φ'(t) = Δ·T − Σᵢ wᵢ zdᵢ clip(zᵢ + t zdᵢ, lᵢ, uᵢ) is non-increasing and piecewise linear: muscle i
    contributes slope −wᵢzdᵢ² while zᵢ + t zdᵢ is inside (lᵢ, uᵢ), i.e. for t in (t_a, t_b). Sorting
    the 2n entry/exit events gives every segment's slope (cumulative sum); φ' at the segment ends is
    another cumulative sum, and the root lies on the first segment where φ' reaches 0.
    """
    n, m = z.shape
    lc, uc = l[:, None], u[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lc - z) / zd, (uc - z) / zd
    moving = zd != 0
    ta = np.where(moving, np.minimum(t1, t2), np.inf)
    tb = np.where(moving, np.maximum(t1, t2), -np.inf)
    wzd2 = w[:, None] * zd * zd
    inside0 = (ta <= 0) & (tb > 0)
    s0 = -np.sum(np.where(inside0, wzd2, 0.0), axis=0)
    ev = np.concatenate([np.where(ta > 0, ta, np.inf), np.where(tb > 0, tb, np.inf)], axis=0)  # (2n, m)
    dv = np.concatenate([-wzd2, wzd2], axis=0)
    order = np.argsort(ev, axis=0)
    E = np.take_along_axis(ev, order, axis=0)
    D = np.take_along_axis(dv, order, axis=0)
    zero = np.zeros((1, m))
    prev = np.concatenate([zero, E], axis=0)  # segment starts (2n+1, m)
    ends = np.concatenate([E, np.full((1, m), np.inf)], axis=0)
    S = s0 + np.concatenate([zero, np.cumsum(D, axis=0)], axis=0)  # slope on each segment
    # A slope within round-off of zero counts as zero (the last segment's is zero exactly when every
    # muscle has reached a bound: the dual is then unbounded along Δ, not maximised far away).
    neg = S < -1e-12 * (np.abs(s0) + np.sum(np.abs(dv), axis=0))
    with np.errstate(invalid="ignore"):
        L = ends - prev
    with np.errstate(invalid="ignore"):
        gain = np.where(np.isinf(L), np.where(neg, -np.inf, np.inf), S * L)
    g0 = _dot(d, T) - np.sum(w[:, None] * zd * np.clip(z, lc, uc), axis=0)  # φ'(0) = −Δ·r
    with np.errstate(invalid="ignore"):
        gstart = g0 + np.concatenate([zero, np.cumsum(gain[:-1], axis=0)], axis=0)
        gend = gstart + gain
    valid = np.isfinite(prev)
    hit = valid & (gend <= 0)
    j = np.argmax(hit, axis=0)
    cols = np.arange(m)
    found = hit[j, cols]
    Sj, gj, pj = S[j, cols], gstart[j, cols], prev[j, cols]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(neg[j, cols], pj + np.maximum(gj, 0.0) / -Sj, pj)
    if not found.all():
        # φ' stays positive: the dual increases without bound along Δ (T outside the attainable set
        # along this ray); keep going past the last event so the iteration makes progress.
        last = np.sum(valid, axis=0) - 1
        t = np.where(found, t, 2.0 * prev[last, cols] + 1.0)
    return np.where(np.isfinite(t) & (t > 0), t, 1e-3)


def newton_rows(
    geo: SharedGeometry | RowGeometry,
    T: np.ndarray,
    l: np.ndarray,
    u: np.ndarray,
    tol: np.ndarray,
    max_iter: int = 40,
    accept: np.ndarray | None = None,
    detect_outside: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Semi-smooth Newton on one chunk: T (3, m) N·mm for the chunk's geometry, target torque
    residual ``tol`` (m,) N·mm. Rows still above it after ``max_iter`` iterations count as converged
    if their residual is within ``accept`` (m,) (default: ``tol``).

    ``detect_outside``: also stop rows whose current multiplier proves T unattainable — with
    h(ν) = Σᵢ max(lᵢ gᵢ·ν, uᵢ gᵢ·ν) the support of the attainable set, ν·T − h(ν) > accept·‖ν‖ means
    T lies farther than ``accept`` beyond the plane ν̂·x = h(ν̂) (for T outside, the dual ascent
    drives ν towards such a separating direction).
    Returns F (n, m) N, ‖r‖ (m,) N·mm, converged (m,) bool, proven unattainable (m,) bool."""
    n, m = geo.n, T.shape[1]
    w = geo.w
    lc, uc, wc = l[:, None], u[:, None], w[:, None]
    F = np.empty((n, m))
    res = np.empty(m)
    conv = np.zeros(m, dtype=bool)
    outside = np.zeros(m, dtype=bool)
    idx = np.arange(m)
    nu = geo.start(T)
    z = geo.z(nu)
    Fi = np.clip(z, lc, uc)
    r = geo.torque(Fi)
    r -= T
    rn2 = _dot(r, r)
    Ti, tol2 = T, tol * tol
    acc = tol if accept is None else accept
    it = 0
    while True:
        ok = rn2 <= tol2
        if detect_outside:
            # wᵢzᵢ = gᵢ·ν, so h(ν) = Σ wᵢ max(lᵢzᵢ, uᵢzᵢ)
            sep = _dot(nu, Ti) - np.sum(wc * np.maximum(lc * z, uc * z), axis=0)
            out = ~ok & (sep > acc[idx] * np.sqrt(_dot(nu, nu)))
            leave = ok | out
        else:
            out, leave = None, ok
        if it >= max_iter or leave.all():
            F[:, idx], res[idx] = Fi, np.sqrt(rn2)
            conv[idx] = ok if accept is None else res[idx] <= accept[idx]
            if out is not None:
                outside[idx] = out & ~conv[idx]
            return F, res, conv, outside
        nleave = int(np.count_nonzero(leave))
        waiting = leave if 0 < nleave < leave.size else None
        if nleave * 8 >= leave.size:
            waiting = None
            # Finished rows leave; the rest are compacted (np.take: the fastest gather on axis 1).
            # Compacting copies every state array, so a handful of finished rows wait: iterating
            # them again is harmless (the Newton step of a solved row is zero).
            kd = np.flatnonzero(leave)
            done = idx[kd]
            F[:, done], res[done] = np.take(Fi, kd, axis=1), np.sqrt(rn2[kd])
            conv[done] = ok[kd]
            if out is not None:
                outside[done] = out[kd]
            k = np.flatnonzero(~leave)
            idx, tol2, rn2 = idx[k], tol2[k], rn2[k]
            nu, z, Fi, r, Ti = (np.take(a, k, axis=1) for a in (nu, z, Fi, r, Ti))
            geo = geo.take(k)
        it += 1
        free = (z > lc) & (z < uc)
        d, sing = geo.direction(free, r)
        if waiting is not None:  # finished rows not compacted away keep their state
            d[:, waiting] = 0.0
            sing &= ~waiting
        nu1 = nu + d
        z1 = geo.z(nu1)
        F1 = np.clip(z1, lc, uc)
        r1 = geo.torque(F1)
        r1 -= Ti
        rn21 = _dot(r1, r1)
        if sing.any():
            # Null-space steps: the dual rises linearly along Δ until the first bound muscle reaches
            # its box (free muscles do not move: gᵢ·Δ = 0); go exactly there (an ascent step).
            j = np.flatnonzero(sing)
            t = _first_breakpoint(np.take(z, j, axis=1), geo.z(d[:, j], j), free[:, j], l, u)
            nj = nu[:, j] + t * d[:, j]
            zj = geo.z(nj, j)
            Fj = np.clip(zj, lc, uc)
            rj = geo.torque_cols(Fj, j) - Ti[:, j]
            nu1[:, j], z1[:, j], F1[:, j], r1[:, j], rn21[j] = nj, zj, Fj, rj, _dot(rj, rj)
        # A step that lands on the solution is taken as is; the others must increase the dual enough.
        check = (rn21 > tol2) & ~sing
        if check.any():
            b = np.flatnonzero(check)
            nb, Tb = np.take(nu, b, axis=1), np.take(Ti, b, axis=1)
            zb, Fb, db = np.take(z, b, axis=1), np.take(Fi, b, axis=1), np.take(d, b, axis=1)
            d0 = _dual(nb, Tb, zb, Fb, wc)
            d1 = _dual(nu1[:, b], Tb, z1[:, b], F1[:, b], wc)
            slope = -_dot(np.take(r, b, axis=1), db)  # ∇d·Δ with ∇d = −r
            bad = d1 < d0 + _ARMIJO * slope - 1e-13 * (np.abs(d0) + 1.0)
            if bad.any():
                j = b[bad]
                dj, nj = db[:, bad], nb[:, bad]
                t = exact_step(zb[:, bad], geo.z(dj, j), Tb[:, bad], dj, w, l, u)
                nj = nj + t * dj
                zj = geo.z(nj, j)
                Fj = np.clip(zj, lc, uc)
                rj = geo.torque_cols(Fj, j) - Tb[:, bad]
                nu1[:, j], z1[:, j], F1[:, j], r1[:, j], rn21[j] = nj, zj, Fj, rj, _dot(rj, rj)
        nu, z, Fi, r, rn2 = nu1, z1, F1, r1, rn21
