"""Batched exact solver of the polynomial recruitment criterion, through its smooth 3-D dual.

    minimise Σᵢ wᵢ aᵢᵖ   subject to   H a = T,   l ≤ a ≤ u          (1 < p ≤ 10, 0 ≤ l)

per row, with H (3, n) the moment matrix in activation units (mm / activation: H = G diag(1/c),
c = λ/F_max, so H a = G F with F = a / c), T in N·mm, a dimensionless (or F in N when not
normalised). The criterion is separable and strictly convex on a ≥ 0, so the Lagrange dual in
ν ∈ R³ (the multiplier of H a = T),

    D(ν) = ν·T − Σᵢ max_{lᵢ≤aᵢ≤uᵢ} (sᵢ aᵢ − wᵢ aᵢᵖ),   s = Hᵀν,

is concave and continuously differentiable, maximised where ∇D = T − H a(ν) = 0 with the primal
recovery a(ν)ᵢ = clip(((sᵢ)₊ / (p wᵢ))^{1/(p−1)}, lᵢ, uᵢ) — the bounds enter by the clip. a(ν) makes
stationarity, complementarity and dual feasibility hold by construction, so the only optimality
condition left is the torque residual ‖T − H a(ν)‖; a row is certified when it is within the
tolerance. Its Hessian is −J, J = Σ_{free} hᵢhᵢᵀ ∂aᵢ/∂sᵢ with ∂aᵢ/∂sᵢ = aᵢ / ((p − 1) sᵢ).

The iteration is Newton's method on D with Armijo backtracking, on all rows at once (rows last,
(3, m)/(n, m) arrays): the step solves (J + μI) Δ = r in closed form (3 × 3 adjugate), μ a tiny
relative regularisation that keeps pieces with fewer than three free muscles solvable (along the
null directions the step is then a long gradient step, cut back by the line search). Rows whose
multiplier separates T from the attainable set (ν·T − h(ν) > tol·‖ν‖, h the support function)
are reported unattainable; rows not converged after ``max_iter`` are reported unconverged, for the
caller to hand to the reference.

Why a Newton method of its own beside the bounded-QP engine (:mod:`._qp_kernel`): for p ≠ 2 the
primal recovery a(ν) is a power of s = Hᵀν, not the clip of a linear function of ν that the engine's
exact free-set steps rely on, so the engine cannot solve it. p = 2 is the bounded QP and goes to the
engine (``recruitment._batched``).
"""

from __future__ import annotations

import numpy as np

from .._sym3 import cofactors

__all__ = ["polynomial_rows", "polynomial_kkt", "polynomial_kkt_with", "polish_multiplier", "primal_polish"]

_ARMIJO = 1e-4
_MAX_HALVINGS = 60
#: Levenberg–Marquardt regularisation of J, relative to its trace (keeps null-direction steps finite).
_REG = 1e-7


def _s(H: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """s = Hᵀν per row: H (3, n) shared or (3, n, m) per row, ν (3, m) → (n, m)."""
    if H.ndim == 2:
        return H.T @ nu
    return H[0] * nu[0] + H[1] * nu[1] + H[2] * nu[2]


def _Ha(H: np.ndarray, a: np.ndarray) -> np.ndarray:
    if H.ndim == 2:
        return H @ a
    out = H[:, 0] * a[0]
    for i in range(1, H.shape[1]):
        out += H[:, i] * a[i]
    return out


def _pow(x: np.ndarray, e: float) -> np.ndarray:
    """xᵉ for x ≥ 0; the exponents of p = 2, 3, 4 by sqrt and products (np.power with a float
    exponent is several times slower, and these are the common criteria)."""
    if e == 1.0:
        return x
    if e == 0.5:
        return np.sqrt(x)
    if e == 2.0:
        return x * x
    if e == 3.0:
        return x * x * x
    if e == 4.0:
        y = x * x
        return y * y
    if e == 1.0 / 3.0:
        return np.cbrt(x)
    return np.power(x, e)


def _recover(s: np.ndarray, wp: np.ndarray, q: float, l: np.ndarray, u: np.ndarray) -> np.ndarray:
    """a(s) = clip((s₊ / (p w))^q, l, u) with q = 1/(p − 1)."""
    return np.clip(_pow(np.maximum(s, 0.0) / wp, q), l, u)


def _dual(nu, T, s, a, w, p):
    """D(ν) = ν·T − Σ (sᵢaᵢ − wᵢaᵢᵖ) per column (a = a(s))."""
    return np.einsum("am,am->m", nu, T) - np.sum(s * a - w * _pow(a, p), axis=0)


_PAIRS = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


def _outer(H: np.ndarray) -> np.ndarray:
    """The products h_x h_y of the six entries of hᵢhᵢᵀ: (6, n) or (6, n, m)."""
    return np.stack([H[x] * H[y] for x, y in _PAIRS])


def _J6(H: np.ndarray, k: np.ndarray, HH: np.ndarray | None = None) -> np.ndarray:
    """The six entries of J = Σᵢ kᵢ hᵢhᵢᵀ per column: H (3, n) or (3, n, m), k (n, m) → (6, m);
    ``HH`` the precomputed :func:`_outer` of H."""
    HH = _outer(H) if HH is None else HH
    if HH.ndim == 2:
        return HH @ k
    return np.einsum("knm,nm->km", HH, k)


def _solve_sym(J6: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Δ = J⁻¹ r for symmetric positive-definite 3×3 J given by its 6 entries (closed form)."""
    (c00, c01, c02, c11, c12, c22), det = cofactors(J6)
    det = np.where(det > 0, det, np.inf)  # a non-positive determinant (rounding): no step
    return np.stack([
        c00 * r[0] + c01 * r[1] + c02 * r[2],
        c01 * r[0] + c11 * r[1] + c12 * r[2],
        c02 * r[0] + c12 * r[1] + c22 * r[2],
    ]) / det


def _start(H: np.ndarray, T: np.ndarray, w: np.ndarray, p: float) -> tuple[np.ndarray, np.ndarray]:
    """Initial multiplier from the unbounded least-effort (p = 2) activations a₂ = W⁻¹Hᵀν₂/2: the ν
    whose stationarity values Hᵀν fit p w |a₂|ᵖ⁻¹ sign(a₂) best (least squares), i.e. the multiplier
    that would make a₂ optimal for exponent p. Also returns the trace of the curvature
    Σ hᵢhᵢᵀ ∂aᵢ/∂sᵢ at activations of a₂'s size (m,), the scale of the Newton regularisation."""
    m = T.shape[1]
    k = np.broadcast_to((1.0 / w)[:, None], (w.size, m))
    J = _J6(H, k)
    tr = J[0] + J[3] + J[5]
    eye6 = np.array([1, 0, 0, 1, 0, 1.0])[:, None]
    nu2 = 2.0 * _solve_sym(J + (1e-12 * tr)[None] * eye6, T)
    a2 = _s(H, nu2) / (2.0 * w[:, None])
    alpha = np.maximum(np.max(np.abs(a2), axis=0), 1e-12)
    # Scaled by α so that the fit is well conditioned whatever the magnitude (ν is rescaled after).
    target = p * w[:, None] * np.sign(a2) * np.power(np.abs(a2) / alpha, p - 1.0)
    M = _J6(H, np.ones((w.size, m)))
    trM = M[0] + M[3] + M[5]
    nu = _solve_sym(M + (1e-12 * trM)[None] * eye6, _Ha(H, target)) * np.power(alpha, p - 1.0)
    kref = np.power(alpha, 2.0 - p)[None] / ((p - 1.0) * p * w[:, None])
    hh = np.sum(H * H, axis=0)
    tr_ref = np.einsum("nm,nm->m", np.broadcast_to(hh if hh.ndim == 2 else hh[:, None], kref.shape), kref)
    return nu, tr_ref


def polynomial_rows(
    H: np.ndarray,
    T: np.ndarray,
    w: np.ndarray,
    l: np.ndarray,
    u: np.ndarray,
    p: float,
    target: np.ndarray,
    accept: np.ndarray,
    *,
    max_iter: int | None = None,
    nu0: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Solve the polynomial criterion for one chunk of rows.

    H (3, n) shared or (3, n, m) per row (mm per unit of a), T (3, m) N·mm, w (n,) > 0, l, u (n,)
    with 0 ≤ l ≤ u, p in (1, 10]. ``target`` (m,) N·mm: the residual Newton aims at; ``accept``
    (m,) N·mm: the residual accepted after ``max_iter`` iterations (and the separation margin).
    ``nu0`` (3, m): a starting multiplier (default: fitted to the unbounded p = 2 solution).
    Returns a (n, m), ‖T − H a‖ (m,) N·mm, converged (m,) bool, proven unattainable (m,) bool and
    the multiplier ν (3, m) with a = a(ν) (the certificate's multiplier)."""
    n, m = H.shape[1], T.shape[1]
    if max_iter is None:
        # The dual grows like |ν|^{p/(p−1)}, close to linear for large p, where Newton needs
        # more (damped) steps.
        max_iter = int(40 + 8 * p)
    q = 1.0 / (p - 1.0)
    wc, lc, uc = w[:, None], l[:, None], u[:, None]
    wp = p * wc
    A = np.empty((n, m))
    NU = np.empty((3, m))
    res = np.empty(m)
    conv = np.zeros(m, dtype=bool)
    outside = np.zeros(m, dtype=bool)
    idx = np.arange(m)
    nu, tr_ref = _start(H, T, w, p)
    if nu0 is not None:
        nu = np.array(nu0, dtype=float)
    Hk = H
    HH = _outer(H)
    Tk, tgt2, acc = T, target * target, accept
    s = _s(Hk, nu)
    a = _recover(s, wp, q, lc, uc)
    r = Tk - _Ha(Hk, a)
    rn2 = np.einsum("am,am->m", r, r)
    d0 = _dual(nu, Tk, s, a, wc, p)
    it = 0
    while True:
        ok = rn2 <= tgt2
        # Support function of the attainable set: h(ν) = Σ max(lᵢsᵢ, uᵢsᵢ).
        if it % 3 == 0 or it >= max_iter:
            # (every third iteration: unattainable rows are the exception, attainable ones pay it)
            sep = np.einsum("am,am->m", nu, Tk) - np.sum(np.maximum(lc * s, uc * s), axis=0)
            out = ~ok & (sep > acc * np.sqrt(np.einsum("am,am->m", nu, nu)))
        else:
            out = np.zeros_like(ok)
        leave = ok | out
        if it >= max_iter or leave.all():
            A[:, idx], res[idx], NU[:, idx] = a, np.sqrt(rn2), nu
            conv[idx] = ok | (np.sqrt(rn2) <= acc)
            outside[idx] = out & ~conv[idx]
            return A, res, conv, outside, NU
        nleave = int(np.count_nonzero(leave))
        # Finished rows leave in batches (compaction copies every state array); until then they
        # wait, frozen (zero step).
        waiting = leave if 0 < nleave * 8 < leave.size else None
        if waiting is None and nleave:
            kd = np.flatnonzero(leave)
            done = idx[kd]
            A[:, done], res[done], NU[:, done] = a[:, kd], np.sqrt(rn2[kd]), nu[:, kd]
            conv[done], outside[done] = ok[kd], out[kd]
            keep = np.flatnonzero(~leave)
            idx, tgt2, acc, tr_ref = idx[keep], tgt2[keep], acc[keep], tr_ref[keep]
            nu, s, a, r, rn2, d0, Tk = (x[..., keep] for x in (nu, s, a, r, rn2, d0, Tk))
            if Hk.ndim == 3:
                Hk, HH = Hk[:, :, keep], HH[:, :, keep]
        it += 1
        free = (a > lc) & (a < uc) & (s > 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            k = np.where(free, q * a / np.where(free, s, 1.0), 0.0)
        J = _J6(Hk, k, HH)
        # Relative regularisation: scale from the curvature of the whole muscle set at this ν.
        tr = J[0] + J[3] + J[5]
        mu = _REG * (tr + tr_ref) + 1e-300
        J = J + mu[None] * np.array([1, 0, 0, 1, 0, 1.0])[:, None]
        step = _solve_sym(J, r)
        slope = np.einsum("am,am->m", r, step)  # ∇D·Δ = r·Δ ≥ 0
        if waiting is not None:
            step[:, waiting] = 0.0  # finished rows waiting for the next compaction stay put
            slope[waiting] = 0.0
        t = np.ones(nu.shape[1])
        # Round 0: every row tries the full step on the full arrays (no gathers: Hk per row is the
        # largest array); the rows that fail back-track on gathered subsets.
        nj = nu + step
        sj = _s(Hk, nj)
        aj = _recover(sj, wp, q, lc, uc)
        dj = _dual(nj, Tk, sj, aj, wc, p)
        good = dj >= d0 + _ARMIJO * slope - 1e-14 * (np.abs(d0) + 1.0)
        if waiting is not None:
            good |= waiting
        if good.all():
            nu, s, a, d0 = nj, sj, aj, dj
            r = Tk - _Ha(Hk, a)
            rn2 = np.einsum("am,am->m", r, r)
            continue
        gm = good[None]
        nu1, s1, a1, d1 = np.where(gm, nj, nu), np.where(gm, sj, s), np.where(gm, aj, a), np.where(good, dj, d0)
        pending = ~good
        j = np.flatnonzero(pending)
        dj, good = dj[j], np.zeros(j.size, dtype=bool)
        for rnd in range(_MAX_HALVINGS):
            if rnd > 0:
                j = np.flatnonzero(pending)
                if j.size == 0:
                    break
                nj = nu[:, j] + t[j] * step[:, j]
                Hj = Hk if Hk.ndim == 2 else Hk[:, :, j]
                sj = _s(Hj, nj)
                aj = _recover(sj, wp, q, lc, uc)
                dj = _dual(nj, Tk[:, j], sj, aj, wc, p)
                good = dj >= d0[j] + _ARMIJO * t[j] * slope[j] - 1e-14 * (np.abs(d0[j]) + 1.0)
                g = j[good]
                nu1[:, g], s1[:, g], a1[:, g], d1[g] = nj[:, good], sj[:, good], aj[:, good], dj[good]
                pending[g] = False
            # Back-tracking by the maximiser of the quadratic through φ(0), φ'(0) and φ(t), kept in
            # [t/10, t/2]: far-too-long steps (null directions) shrink tenfold per round.
            b = ~good
            tj = t[j[b]]
            curv = (dj[b] - d0[j[b]] - slope[j[b]] * tj) / (tj * tj)  # < 0 for a failed trial
            with np.errstate(divide="ignore", invalid="ignore"):
                tq = np.where(curv < 0, -slope[j[b]] / (2.0 * curv), 0.5 * tj)
            t[j[b]] = np.clip(np.nan_to_num(tq, nan=0.5 * tj[0] if tj.size else 0.0), 0.1 * tj, 0.5 * tj)
        nu, s, a, d0 = nu1, s1, a1, d1
        r = Tk - _Ha(Hk, a)
        rn2 = np.einsum("am,am->m", r, r)


def primal_polish(H: np.ndarray, T: np.ndarray, x: np.ndarray, w: np.ndarray, l: np.ndarray, u: np.ndarray,
                  p: float, iters: int = 30) -> np.ndarray | None:
    """Newton on the KKT equations of one row restricted to the support of another solver's answer x
    (n,): unknowns a_S (muscles clearly inside their box) and ν, equations p wᵢaᵢᵖ⁻¹ = hᵢ·ν (i ∈ S)
    and H_S a_S = T − H_rest x_rest (the others at the bound x is closest to). In the primal the
    criterion is flat near aᵢ = 0 where the dual is steep, so this converges where dual Newton
    struggles (large p, activations of 10⁻⁴). Returns the activations or None."""
    n = x.size
    span = u - l
    S = (x > l + 1e-6 * (1 + np.minimum(span, 1.0))) & (x < u - 1e-6 * (1 + np.minimum(span, 1.0)))
    a = np.where(S, x, np.where(x - l <= u - x, l, u))
    k = int(S.sum())
    if k == 0:
        return a
    HS = H[:, S]
    rhs = T - H[:, ~S] @ a[~S]
    y = a[S].copy()
    nu = np.linalg.lstsq(HS.T, p * w[S] * _pow(y, p - 1.0), rcond=None)[0]
    for _ in range(iters):
        F1 = p * w[S] * _pow(np.maximum(y, 0.0), p - 1.0) - HS.T @ nu
        F2 = HS @ y - rhs
        if np.max(np.abs(F2)) <= 1e-14 * (1 + np.abs(rhs).max()) and np.max(np.abs(F1)) <= 1e-13 * (1 + np.abs(HS.T @ nu).max()):
            break
        Jm = np.zeros((k + 3, k + 3))
        Jm[:k, :k] = np.diag(p * (p - 1.0) * w[S] * _pow(np.maximum(y, 0.0), p - 2.0))
        Jm[:k, k:] = -HS.T
        Jm[k:, :k] = HS
        try:
            d = np.linalg.lstsq(Jm, -np.concatenate([F1, F2]), rcond=None)[0]
        except np.linalg.LinAlgError:
            return None
        t = 1.0
        while np.any(y + t * d[:k] < 0) and t > 1e-12:  # stay in the domain a ≥ 0
            t *= 0.5
        y, nu = y + t * d[:k], nu + t * d[k:]
    if np.any(y < l[S] - 1e-12) or np.any(y > u[S] + 1e-12):
        return None
    a[S] = np.clip(y, l[S], u[S])
    return a


def polish_multiplier(H: np.ndarray, a: np.ndarray, w: np.ndarray, l: np.ndarray, u: np.ndarray, p: float) -> np.ndarray:
    """The multiplier that makes activations a (n,) of one row (H (3, n)) stationary, fitted by
    least squares on its clearly free muscles: a start for Newton from another solver's answer."""
    span = u - l
    free = (a > l + 1e-6 * (1 + np.minimum(span, 1.0))) & (a < u - 1e-6 * (1 + np.minimum(span, 1.0)))
    wt = free.astype(float) + 1e-9
    g = p * w * _pow(np.maximum(a, 0.0), p - 1.0)
    M = (H * wt) @ H.T
    return np.linalg.lstsq(M, (H * wt) @ g, rcond=None)[0]


def polynomial_kkt_with(H, T, a, nu, w, l, u, p, tol=1e-9) -> np.ndarray:
    """Relative KKT violation of activations a (n, m) with a given multiplier ν (3, m), rows last:
    H (3, n) or (3, n, m), T (3, m). The same conditions and scales as :func:`polynomial_kkt`, with
    ν supplied (the solver's) instead of searched for: a violation near zero is a certificate (an
    explicit multiplier satisfying every condition), a large one only says this ν does not prove it."""
    lc, uc = l[:, None], u[:, None]
    grad = p * w[:, None] * _pow(np.maximum(a, 0.0), p - 1.0)
    g = grad - _s(H, nu)
    span = np.maximum(u - l, 0.0)[:, None]
    pinned = span <= tol * (1.0 + np.abs(uc))
    at_l = ((a - lc) <= tol * (1.0 + span)) & ~pinned
    at_u = ((uc - a) <= tol * (1.0 + span)) & ~at_l & ~pinned
    free = ~(at_l | at_u | pinned)
    v = np.maximum.reduce([np.max(np.where(free, np.abs(g), 0.0), axis=0), np.max(np.where(at_l, -g, 0.0), axis=0),
                           np.max(np.where(at_u, g, 0.0), axis=0)]) / (1.0 + np.max(np.abs(grad), axis=0))
    r = _Ha(H, a) - T
    resid = np.sqrt(np.einsum("am,am->m", r, r)) / (1.0 + np.sqrt(np.einsum("am,am->m", T, T)))
    box = np.max(np.maximum(lc - a, 0.0) + np.maximum(a - uc, 0.0), axis=0) / (1.0 + min(float(np.max(u)), 1.0))
    return np.maximum.reduce([resid, box, v])


def polynomial_kkt(H, T, a, w, l, u, p, tol=1e-9):
    """Relative KKT violation of a polynomial-criterion solution, from the activations alone
    (independent of how they were found). H (N|1, 3, n), T (N, 3), a (N, n) → (N,).

    Conditions: H a = T; l ≤ a ≤ u; a multiplier ν with gᵢ := p wᵢ aᵢᵖ⁻¹ − hᵢ·ν = 0 on free muscles,
    ≥ 0 at the lower bound, ≤ 0 at the upper (pinned muscles, l = u, have no sign condition). The
    best ν: least squares when the free muscles span three axes; with two, ν = ν₀ + θ e (e ⊥ both
    free columns) and the best θ is found among the breakpoints of the piecewise-linear violation;
    with fewer, ν = 0 is tried, and rows it does not certify get the small LP of :func:`_mult_lp`.
    Torque terms are relative to 1 + ‖T‖, gradient terms to 1 + max|∇|."""
    N, n = a.shape
    Hb = np.broadcast_to(H, (N, 3, n))
    grad = p * w[None] * np.power(np.maximum(a, 0.0), p - 1.0)
    span = np.maximum(u - l, 0.0)
    pinned = np.broadcast_to(span <= tol * (1.0 + np.abs(u)), (N, n))
    at_l = ((a - l) <= tol * (1.0 + span)) & ~pinned
    at_u = ((u - a) <= tol * (1.0 + span)) & ~at_l & ~pinned
    free = ~(at_l | at_u | pinned)
    gs = 1.0 + np.max(np.abs(grad), axis=1)
    sign = np.where(at_l, 1.0, np.where(at_u, -1.0, 0.0))  # required sign of g on bound muscles

    def violation(g, rows=slice(None)):
        fr, sg = free[rows], sign[rows]
        return np.maximum(np.max(np.where(fr, np.abs(g), 0.0), axis=1), np.max(np.maximum(-sg * g, 0.0), axis=1))

    fw = free.astype(float)
    M = np.einsum("Nai,Ni,Nbi->Nab", Hb, fw, Hb)
    b = np.einsum("Nai,Ni,Ni->Na", Hb, fw, grad)
    lam, V = np.linalg.eigh(M)
    top = np.maximum(lam[:, -1:], 1e-300)
    keep = lam > 1e-10 * top
    rank = keep.sum(axis=1)
    inv = np.where(keep, 1.0 / np.where(keep, lam, 1.0), 0.0)
    nu = np.einsum("Nab,Nb,Ncb,Nc->Na", V, inv, V, b)
    g = grad - np.einsum("Nai,Na->Ni", Hb, nu)
    v = np.where(rank == 3, violation(g), np.inf)
    two = np.flatnonzero(rank == 2)
    if two.size:
        e = V[two, :, 0]  # the null direction of the free columns
        c = np.einsum("Nai,Na->Ni", Hb[two], e)  # g(θ) = g₀ − θ c
        g0 = g[two]
        with np.errstate(divide="ignore", invalid="ignore"):
            th = np.where((sign[two] != 0) & (np.abs(c) > 0), g0 / c, 0.0)
        cand = np.concatenate([th, np.zeros((two.size, 1))], axis=1)  # (k, n + 1)
        gk = g0[:, None, :] - cand[:, :, None] * c[:, None, :]
        fr, sg = free[two][:, None, :], sign[two][:, None, :]
        vk = np.maximum(np.max(np.where(fr, np.abs(gk), 0.0), axis=2), np.max(np.maximum(-sg * gk, 0.0), axis=2))
        v[two] = vk.min(axis=1)
    low = np.flatnonzero(rank < 2)
    if low.size:
        v0 = violation(grad[low], low)
        v[low] = v0
        for j in low[v0 > 1e-9 * gs[low]]:  # rare: torques on an edge of the attainable set
            v[j] = _mult_lp(Hb[j], grad[j], free[j], sign[j])
    resid = np.linalg.norm(np.einsum("Nai,Ni->Na", Hb, a) - T, axis=1) / (1.0 + np.linalg.norm(T, axis=1))
    box = np.max(np.maximum(l - a, 0.0) + np.maximum(a - u, 0.0), axis=1) / (1.0 + min(float(np.max(u)), 1.0))
    return np.maximum.reduce([resid, box, v / gs])


def _mult_lp(H: np.ndarray, grad: np.ndarray, free: np.ndarray, sign: np.ndarray) -> float:
    """min over ν of the largest violation of grad = Hᵀν (free) and sign·(grad − Hᵀν) ≥ 0 (bound), by
    HiGHS: variables (ν, s), minimise s. H (3, n)."""
    from scipy.optimize import linprog

    rows, rhs = [], []
    for i in range(H.shape[1]):
        if free[i]:  # |gradᵢ − hᵢ·ν| ≤ s
            rows += [np.append(-H[:, i], -1.0), np.append(H[:, i], -1.0)]
            rhs += [-grad[i], grad[i]]
        elif sign[i] != 0:  # −sign (gradᵢ − hᵢ·ν) ≤ s
            rows.append(np.append(sign[i] * H[:, i], -1.0))
            rhs.append(sign[i] * grad[i])
    if not rows:
        return 0.0
    res = linprog(np.array([0, 0, 0, 1.0]), A_ub=np.array(rows), b_ub=np.array(rhs),
                  bounds=[(None, None)] * 3 + [(0, None)], method="highs")
    return float(res.fun) if res.status == 0 else float("inf")
