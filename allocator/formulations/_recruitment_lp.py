"""Batched exact solver of the linear and min–max recruitment criteria by vertex enumeration.

Per row, with H (3, n) in activation units (mm per unit of a), T (3,) N·mm, 0 ≤ l ≤ u, w > 0:

* ``linear``:  minimise Σ wᵢaᵢ            subject to  H a = T,  l ≤ a ≤ u;
* ``min_max``: minimise t  subject to  H a = T,  l ≤ a ≤ u,  wᵢaᵢ ≤ t  (t = maxᵢ wᵢaᵢ).

Both are linear programs over a bounded polytope, so an optimum lies at a vertex, and with the six
muscles of an eye the vertices are few enough to enumerate on every row at once (the loops run
over muscle combinations, never over rows):

* linear — a vertex has three *basic* muscles B with independent columns, the other n − 3 at a
  bound: a_B = H_B⁻¹ (T − H_N a_N), C(n, 3) · 2ⁿ⁻³ candidates. Its dual ν = H_B⁻ᵀ w_B gives reduced
  costs rᵢ = wᵢ − hᵢ·ν; the vertex is optimal when rᵢ ≥ 0 for muscles at the lower bound and ≤ 0 at
  the upper (LP duality).
* min_max — a vertex has two free muscles f₁, f₂; each other muscle is at its lower bound, at its
  upper bound, or at the cap (wᵢaᵢ = t), at least one at the cap: unknowns (a_f₁, a_f₂, t) from
  [h_f₁, h_f₂, Σ_cap hᵢ/wᵢ] x = T − Σ_lower hᵢlᵢ − Σ_upper hᵢuᵢ, C(n, 2)(3ⁿ⁻² − 2ⁿ⁻²) candidates.
  KKT: ν ⊥ h_f₁, h_f₂, so ν = (h_f₁ × h_f₂) / det with Σ_cap μᵢ = 1, μᵢ = hᵢ·ν / wᵢ ≥ 0 on cap
  muscles, hᵢ·ν ≤ 0 at the lower bound, ≥ 0 at the upper.

The optimum is the feasible candidate of least cost. The tie-break (least Σ aᵢ² among optimal
solutions) needs no work when the optimal vertices are all the same point — the optimal face, the
convex hull of its vertices, is then that point, so the LP solution is unique; rows whose optimal
vertices differ (a face of optimal solutions) are reported *ambiguous*, for the caller's
reference path. Every accepted row carries its certificate: the dual violation of the best optimal
candidate (0 up to rounding when its basis is dual feasible).
"""

from __future__ import annotations

from itertools import combinations, product

import numpy as np

__all__ = ["lp_rows", "lp_candidates", "CRITERIA_LP"]

CRITERIA_LP = ("linear", "min_max")


def lp_candidates(criterion: str, n: int) -> tuple[int, int]:
    """(bases or free pairs, vertex candidates) the full enumeration visits per row on n muscles:
    linear C(n, 3) and C(n, 3)·2ⁿ⁻³, min_max C(n, 2) and C(n, 2)·(3ⁿ⁻² − 2ⁿ⁻²) (exponential in n)."""
    from math import comb

    if criterion == "linear":
        return comb(n, 3), comb(n, 3) * 2 ** max(0, n - 3)
    return comb(n, 2), comb(n, 2) * (3 ** max(0, n - 2) - 2 ** max(0, n - 2))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products along axis 0 of (3, ...) arrays."""
    return np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _dot3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


class _Best:
    """Running selection over candidates (K at a time) for one chunk of m rows."""

    def __init__(self, n: int, m: int, cost_tol: float, point_tol: float):
        self.cost = np.full(m, np.inf)
        self.norm = np.full(m, np.inf)
        self.a = np.full((n, m), np.nan)
        self.cert = np.full(m, np.inf)
        self.spread = np.zeros(m)
        self.cost_tol, self.point_tol = cost_tol, point_tol
        self._opt: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []

    def add(self, a: np.ndarray, cost: np.ndarray, feasible: np.ndarray, viol: np.ndarray) -> None:
        """a (K, n, m), cost/feasible/viol (K, m)."""
        c = np.where(feasible, cost, np.inf)
        self._opt.append((a, c, viol, np.einsum("knm,knm->km", a, a)))
        self.cost = np.minimum(self.cost, c.min(axis=0))

    def finish(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Returns a (n, m), optimal value (m,), certificate (m,), ambiguous (m,) bool."""
        thr = self.cost + self.cost_tol * (1.0 + np.abs(self.cost))
        m = self.cost.size
        cols = np.arange(m)
        for a, c, viol, nrm in self._opt:
            opt = c <= thr
            nr = np.where(opt, nrm, np.inf)
            k = np.argmin(nr, axis=0)
            better = nr[k, cols] < self.norm
            self.norm = np.where(better, nr[k, cols], self.norm)
            self.a[:, better] = a[k[better], :, cols[better]].T
            self.cert = np.minimum(self.cert, np.where(opt, viol, np.inf).min(axis=0))
        for a, c, viol, nrm in self._opt:
            opt = c <= thr
            dist = np.max(np.abs(a - self.a[None]), axis=1)
            self.spread = np.maximum(self.spread, np.where(opt, dist, 0.0).max(axis=0))
        ambiguous = self.spread > self.point_tol
        return self.a, self.cost, self.cert, ambiguous


def _cramer(c0, c1, c2, rhs):
    """Solve [c0 c1 c2] x = rhs by Cramer's rule, broadcasting over trailing axes; also the
    relative determinant |det| / (‖c0‖‖c1‖‖c2‖) (a product of sines)."""
    x12 = _cross(c1, c2)
    det = _dot3(c0, x12)
    sc = np.sqrt(_dot3(c0, c0) * _dot3(c1, c1) * _dot3(c2, c2))
    rel = np.abs(det) / np.maximum(sc, 1e-300)
    d = np.where(rel > 1e-10, det, np.inf)
    x = np.stack([_dot3(rhs, x12), _dot3(c0, _cross(rhs, c2)), _dot3(c0, _cross(c1, rhs))]) / d
    return x, det, rel > 1e-10


def _linear(H, T, w, l, u, ftol):
    n, m = H.shape[1], T.shape[1]
    best = _Best(n, m, 1e-10, 1e-7)
    pinned = (u - l) <= 0
    for B in combinations(range(n), 3):
        N_ = [j for j in range(n) if j not in B]
        hb = [H[:, j] for j in B]  # (3, m') each
        # All 2^|N| nonbasic assignments at once: axis 0 of the candidate arrays.
        assign = np.array(list(product((0, 1), repeat=len(N_))), dtype=bool)  # (K, |N|)
        aN = np.where(assign, u[N_], l[N_])  # (K, |N|)
        HN = H[:, N_]  # (3, |N|, m')
        rhs = T[:, None, :] - np.einsum("akm,Kk->aKm", HN, aN)  # (3, K, m)
        x, det, ok = _cramer(hb[0][:, None], hb[1][:, None], hb[2][:, None], rhs)  # (3, K, m)
        K = assign.shape[0]
        a = np.empty((K, n, m))
        a[:, list(B), :] = np.transpose(x, (1, 0, 2))
        a[:, N_, :] = aN[:, :, None]
        feasible = np.broadcast_to(ok, (K, m)) & np.all(x >= (l[list(B)] - ftol)[:, None, None], axis=0) & \
            np.all(x <= (u[list(B)] + ftol)[:, None, None], axis=0)
        cost = np.einsum("n,Knm->Km", w, a)
        # Dual: ν with h_b·ν = w_b for b ∈ B (the transposed system, by the same Cramer rule).
        nu = _solve_transposed(hb, w[list(B)])
        r = w[N_][:, None] - np.einsum("akm,am->km", np.broadcast_to(HN, (3, len(N_), nu.shape[1])), nu)  # (|N|, m')
        sgn = np.where(assign, -1.0, 1.0)  # lower: r ≥ 0; upper: r ≤ 0 → violation max(−sgn r, 0)
        v = np.maximum(-sgn[:, :, None] * r[None], 0.0)
        v = np.where(pinned[N_][None, :, None], 0.0, v)
        viol = np.broadcast_to(v.max(axis=1), (K, m)) / (1.0 + np.max(np.abs(w)))
        best.add(a, cost, feasible, viol)
    return best.finish()


def _solve_transposed(hb, wb):
    """ν with hᵦ·ν = wᵦ for the three columns hb (each (3, m')): ν = Σ wᵦ (cross of the other two) / det."""
    c0, c1, c2 = hb
    x12, x20, x01 = _cross(c1, c2), _cross(c2, c0), _cross(c0, c1)
    det = _dot3(c0, x12)
    d = np.where(np.abs(det) > 0, det, np.inf)
    return (wb[0] * x12 + wb[1] * x20 + wb[2] * x01) / d


def _min_max(H, T, w, l, u, ftol):
    n, m = H.shape[1], T.shape[1]
    best = _Best(n, m, 1e-10, 1e-7)
    pinned = (u - l) <= 0
    for f in combinations(range(n), 2):
        R = [j for j in range(n) if j not in f]
        states = np.array([s for s in product((0, 1, 2), repeat=len(R)) if 2 in s])  # 0 lower, 1 upper, 2 cap
        K = states.shape[0]
        cap, up, lo = states == 2, states == 1, states == 0
        HR = H[:, R]  # (3, |R|, m')
        hc = np.einsum("akm,Kk->aKm", HR, cap / w[R])  # (3, K, m')
        fixed = np.where(up, u[R], np.where(lo, l[R], 0.0))  # (K, |R|)
        rhs = T[:, None, :] - np.einsum("akm,Kk->aKm", HR, fixed)  # (3, K, m)
        h1, h2 = H[:, f[0]][:, None], H[:, f[1]][:, None]
        x, det, ok = _cramer(h1, h2, hc, rhs)  # x = (a_f1, a_f2, t)
        t = x[2]
        a = np.empty((K, n, m))
        a[:, f[0]], a[:, f[1]] = x[0], x[1]
        a[:, R, :] = np.where(cap[:, :, None], t[:, None, :] / w[R][None, :, None], fixed[:, :, None])
        feasible = np.broadcast_to(ok, (K, m)) & np.all(a >= (l - ftol)[None, :, None], axis=1) & \
            np.all(a <= (u + ftol)[None, :, None], axis=1) & \
            np.all(w[None, :, None] * a <= t[:, None, :] + ftol * np.max(w), axis=1)
        # KKT multiplier: ν = (h_f1 × h_f2) / det, so Σ_cap μ = hc·ν = 1.
        nu = _cross(h1, h2) / np.where(ok, det, np.inf)  # (3, K, m')
        hnu = np.einsum("akm,aKm->Kkm", np.broadcast_to(HR, (3, len(R), nu.shape[2])), nu) / w[R][None, :, None]
        v = np.where(cap[:, :, None], -hnu, np.where(lo[:, :, None], hnu, -hnu))
        v = np.where(pinned[R][None, :, None] & ~cap[:, :, None], 0.0, np.maximum(v, 0.0))
        viol = np.broadcast_to(v.max(axis=1), (K, m))
        best.add(a, t, feasible, viol)
    return best.finish()


def _linear_fast(H, T, w, l, u, ftol):
    """Dual-driven candidates: one per basis, its nonbasic muscles at the bound their reduced cost
    points to (rᵢ > 0 → lower, rᵢ < 0 → upper), so every candidate is dual feasible and a primal
    feasible one is optimal. Unique when every nonbasic reduced cost is nonzero (strict
    complementarity). Returns a, value, certified-unique (m,)."""
    n, m = H.shape[1], T.shape[1]
    a_out = np.full((n, m), np.nan)
    val = np.full(m, np.inf)
    found = np.zeros(m, dtype=bool)
    wscale = 1.0 + float(np.max(w))
    for B in combinations(range(n), 3):
        N_ = [j for j in range(n) if j not in B]
        hb = [H[:, j] for j in B]
        nu = _solve_transposed(hb, w[list(B)])  # (3, m')
        HN = H[:, N_]
        r = w[N_][:, None] - np.einsum("akm,am->km", np.broadcast_to(HN, (3, len(N_), nu.shape[1])), nu)
        aN = np.where(r < 0, u[N_][:, None], l[N_][:, None])  # (|N|, m')
        strict = np.all((np.abs(r) > 1e-9 * wscale) | ((u - l)[N_] <= 0)[:, None], axis=0)
        rhs = T - np.einsum("akm,km->am", np.broadcast_to(HN, (3, len(N_), max(aN.shape[1], 1))), aN)
        x, det, ok = _cramer(hb[0], hb[1], hb[2], rhs)
        feas = ok & np.all(x >= (l[list(B)] - ftol)[:, None], axis=0) & np.all(x <= (u[list(B)] + ftol)[:, None], axis=0)
        good = np.broadcast_to(feas & strict, (m,)) & ~found
        if good.any():
            g = np.flatnonzero(good)
            a_out[np.ix_(list(B), g)] = x[:, g]
            a_out[np.ix_(N_, g)] = np.broadcast_to(aN, (len(N_), m))[:, g]
            val[g] = np.einsum("n,nm->m", w, a_out[:, g])
            found[g] = True
    return a_out, val, found


def _min_max_fast(H, T, w, l, u, ftol):
    """Dual-driven candidates: for each free pair and orientation ±(h_f₁ × h_f₂) = ν direction, the
    other muscles go to the cap where hᵢ·ν > 0 and to the lower bound where hᵢ·ν < 0 (so every
    candidate satisfies the sign conditions of the KKT multiplier); a primal-feasible one (box,
    caps wᵢaᵢ = t ≤ wᵢuᵢ, wᵢlᵢ ≤ t) is optimal, and unique when every non-free muscle has hᵢ·ν ≠ 0.
    Rows needing an upper bound below the cap are left to the full enumeration."""
    n, m = H.shape[1], T.shape[1]
    a_out = np.full((n, m), np.nan)
    val = np.full(m, np.inf)
    found = np.zeros(m, dtype=bool)
    for f in combinations(range(n), 2):
        R = [j for j in range(n) if j not in f]
        h1, h2 = H[:, f[0]], H[:, f[1]]
        nrm = _cross(h1, h2)  # (3, m')
        HR = H[:, R]
        hn = np.einsum("akm,am->km", np.broadcast_to(HR, (3, len(R), nrm.shape[1])), nrm)  # (|R|, m')
        hs = np.sqrt(np.sum(HR * HR, axis=0) * np.sum(nrm * nrm, axis=0)[None])
        strict = np.all(np.abs(hn) > 1e-9 * hs, axis=0)
        for sgn in (1.0, -1.0):
            cap = sgn * hn > 0  # (|R|, m')
            hc = np.einsum("akm,km->am", np.broadcast_to(HR, (3, len(R), cap.shape[1])), cap / w[R][:, None])
            fixed = np.where(cap, 0.0, l[R][:, None])
            rhs = T - np.einsum("akm,km->am", np.broadcast_to(HR, (3, len(R), fixed.shape[1])), fixed)
            x, det, ok = _cramer(h1, h2, hc, rhs)
            t = x[2]
            aR = np.where(cap, t[None] / w[R][:, None], fixed)
            a = np.empty((n, m))
            a[f[0]], a[f[1]], a[R] = x[0], x[1], aR
            # ν = (h_f1 × h_f2)/det must point along sgn·nrm (Σ_cap μ = 1 > 0): det·sgn > 0.
            feas = ok & (sgn * det > 0) & np.any(cap, axis=0) & strict
            feas = feas & np.all(a >= (l - ftol)[:, None], axis=0) & np.all(a <= (u + ftol)[:, None], axis=0)
            feas = feas & np.all(w[:, None] * a <= t[None] + ftol * np.max(w), axis=0)
            good = np.broadcast_to(feas, (m,)) & ~found
            if good.any():
                g = np.flatnonzero(good)
                a_out[:, g], val[g], found[g] = a[:, g], t[g], True
    return a_out, val, found


def lp_rows(criterion: str, H: np.ndarray, T: np.ndarray, w: np.ndarray, l: np.ndarray, u: np.ndarray,
            ftol: float = 1e-10) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Solve one chunk. H (3, n) shared or (3, n, m) per row, T (3, m) N·mm, w, l, u (n,).
    ``ftol``: feasibility tolerance in units of a.

    First the dual-driven candidates (few per row; a feasible one is optimal and unique by strict
    complementarity); the rows they leave open get the full vertex enumeration.
    Returns a (n, m) (NaN where no vertex is feasible: T unattainable or H rank-deficient), optimal
    value (m,) (inf where infeasible), certificate (m,) (relative dual violation) and ambiguous (m,)
    (optimal vertices that are not one point: the tie-break is the caller's)."""
    if H.ndim == 2:
        H = H[:, :, None]
    ft = ftol * (1.0 + min(float(np.max(u)), 1.0))  # not the (capped) box of a tiny torque's units
    fast = _linear_fast if criterion == "linear" else _min_max_fast
    full = _linear if criterion == "linear" else _min_max
    a, val, found = fast(H, T, w, l, u, ft)
    cert = np.where(found, 0.0, np.inf)
    amb = np.zeros(T.shape[1], dtype=bool)
    rest = np.flatnonzero(~found)
    if rest.size:
        Hr = H if H.shape[2] == 1 else H[:, :, rest]
        a2, v2, c2, m2 = full(Hr, T[:, rest], w, l, u, ft)
        a[:, rest], val[rest], cert[rest], amb[rest] = a2, v2, c2, m2
    return a, val, cert, amb
