"""The optimality certificate of the bounded QP: one set of conditions, one set of thresholds, computed
from the forces alone (independent of the solver that produced them).

The problem (per row; G (3, n) mm, T (3,) N·mm, F (n,) N, w (n,) 1/N², a (3,) 1/(N·mm)²)::

    phase 1   τ* = G F* with F* ∈ argmin Σₖ aₖ (G F − T)ₖ²   s.t. l ≤ F ≤ u
    phase 2   min ½ Σᵢ wᵢ Fᵢ² + Σᵢ cᵢ Fᵢ   s.t.  G F = τ*,  l ≤ F ≤ u

(τ* = T when T is attainable; c (n,) 1/N the linear term, zero unless given; l, u, c may differ
from row to row). F is optimal iff, with d = a ⊙ (G F − T) and γ = Gᵀd:

1. **box**: l ≤ F ≤ u;
2. **torque** (attainable rows): ‖G F − T‖ ≤ the torque tolerance (the caller's, absolute, N·mm);
3. **phase 1** (unattainable rows): γᵢ = 0 for a muscle strictly inside its box, γᵢ ≥ 0 at a lower
   bound, γᵢ ≤ 0 at an upper bound. Muscles with γᵢ ≠ 0 are fixed at their bound by phase 1; the
   rest (γᵢ = 0: *undetermined*) are what phase 2 may move;
4. **phase 2** (on the undetermined muscles; all muscles when attainable): a multiplier ν ∈ R³ with
   μᵢ = wᵢFᵢ + cᵢ − gᵢ·ν = 0 (stationarity W F + c − Gᵀν − μ = 0) inside the box, μᵢ ≥ 0 at a lower and ≤ 0 at an upper bound. When the
   undetermined columns of an unattainable row are independent, G F = τ* fixes them: F is the only
   phase-1 solution and this condition holds trivially.

Muscles pinned by l = u take part in no sign condition. A muscle counts as at a bound when its
distance to it is within ``max(force_tol, THRESHOLDS.bound · (uᵢ − lᵢ))``; near a bound it must
satisfy the weaker (bound) condition only.

**Scale-aware thresholds.** Each condition is a sum of terms, and its violation is measured
relative to the magnitude of those terms (the quantity its rounding and a solver's accuracy scale
with), so one threshold serves every weight, axis weight and torque magnitude:

* box: relative to the row's force scale s_F = max(|lᵢ|, |uᵢ|, |Fᵢ|) (N);
* torque: ‖G F − T‖ / (1 + ‖T‖) is reported; the caller's tolerance decides (it is not a certificate
  threshold but the definition of *attainable*);
* phase 1: |γᵢ| relative to pᵢ = Σₖ |Gₖᵢ| aₖ (Σⱼ |Gₖⱼ| s_F + |Tₖ|) — every term of gᵢ·d expanded —
  and a separation proof that T is unattainable (the duality gap of phase 1 below half the squared
  residual; :func:`phase1_violation`);
* phase 2: |μᵢ| relative to wᵢ s_F + |cᵢ| + Σₖ |Gₖᵢ| |νₖ|.

The certificate of a row is the largest of these relative violations (dimensionless); the row is
certified when it is ≤ ``THRESHOLDS.kkt`` and (attainable rows) the torque is within tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Thresholds", "THRESHOLDS", "kkt_violation", "certify_rows", "phase1_violation", "box_violation",
           "near_bounds", "safe_norm"]


@dataclass(frozen=True)
class Thresholds:
    """The certificate's thresholds (dimensionless, relative to the scales in the module doc).

    ``kkt``: largest accepted relative violation of any optimality condition. ``bound``: relative
    distance (of the box width uᵢ − lᵢ) within which a muscle may count as at its bound, and the
    relative amount by which a third-party solver's answer may leave the box before it is rejected
    rather than rounded onto it. ``gap``: largest accepted relative duality gap of phase 1 (the least
    weighted torque error is then certified to that relative accuracy, and T proven unattainable)."""

    kkt: float = 1e-7
    bound: float = 1e-7
    gap: float = 1e-6


THRESHOLDS = Thresholds()
_TINY = np.finfo(float).tiny


def safe_norm(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """Euclidean norm that does not overflow for entries up to the largest float (scaled by max |x|)."""
    x = np.moveaxis(np.asarray(x, dtype=float), axis, -1)
    with np.errstate(over="ignore", invalid="ignore"):
        plain = np.asarray(np.sqrt(np.einsum("...i,...i->...", x, x)))
    # The plain norm is exact unless a square overflowed (inf) or underflowed (the norm below 1e-150);
    # only those entries are rescaled (usually none: one pass instead of five).
    redo = ~(plain < 1e150) | (plain < 1e-150)
    if not redo.any():
        return plain if plain.ndim else plain[()]
    if plain.ndim == 0:
        return _scaled_norm(x, -1)
    plain[redo] = _scaled_norm(x[redo], -1)
    return plain


def _scaled_norm(x: np.ndarray, axis: int) -> np.ndarray:
    m = np.max(np.abs(x), axis=axis, keepdims=True)
    safe = np.where(m > 0, m, 1.0)
    with np.errstate(over="ignore", invalid="ignore"):
        out = np.squeeze(m, axis=axis) * np.sqrt(np.sum((x / safe) ** 2, axis=axis))
    return out


# ------------------------------------------------------------------ vectorised terms (rows last)
# Layout: G (3, n) shared or (3, n, m) per row; T (3, m); F (n, m); w (n,); l, u (n,) shared or
# (n, m) per row; a (3,).
def _cols(x: np.ndarray) -> np.ndarray:
    """A per-muscle quantity, (n,) shared or (n, m) per row, as an array that broadcasts with (n, m)."""
    return x[:, None] if x.ndim == 1 else x


def _torque(G: np.ndarray, F: np.ndarray) -> np.ndarray:
    return G @ F if G.ndim == 2 else np.einsum("anm,nm->am", G, F)


def _gradient(G: np.ndarray, d: np.ndarray) -> np.ndarray:
    return G.T @ d if G.ndim == 2 else np.einsum("anm,am->nm", G, d)


def force_scale(F: np.ndarray, l: np.ndarray, u: np.ndarray) -> np.ndarray:
    """(m,) s_F = max(|lᵢ|, |uᵢ|, |Fᵢ|) over the muscles (N), at least the smallest normal float."""
    b = np.max(np.maximum(np.abs(_cols(l)), np.where(np.isfinite(_cols(u)), np.abs(_cols(u)), 0.0)), axis=0,
               initial=0.0)
    return np.maximum(np.maximum(np.max(np.abs(F), axis=0), b), _TINY)


def near_bounds(F: np.ndarray, l: np.ndarray, u: np.ndarray, force_tol: float,
                th: Thresholds = THRESHOLDS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(near lower, near upper, pinned) masks (n, m): within max(force_tol, th.bound·(u − l)) of the
    bound. A pinned muscle (l = u) counts as near both (it takes part in no sign condition)."""
    lc, uc = _cols(l), _cols(u)
    span = np.maximum(uc - lc, 0.0)
    pinned = np.broadcast_to(span <= 0, F.shape)
    eps = np.maximum(force_tol, th.bound * span)
    near_l = ((F - lc) <= eps) | pinned
    near_u = ((uc - F) <= eps) | pinned
    return near_l, near_u, pinned


def _sign_violation(x: np.ndarray, near_l: np.ndarray, near_u: np.ndarray) -> np.ndarray:
    """Violation of "x = 0 inside, x ≥ 0 at a lower bound, x ≤ 0 at an upper bound" per entry (a muscle
    near both bounds, or pinned, may have either sign): |x| inside, max(−x, 0) near l, max(x, 0) near u."""
    return np.maximum(np.where(near_l, 0.0, x), np.where(near_u, 0.0, -x))


def box_violation(F: np.ndarray, l: np.ndarray, u: np.ndarray) -> np.ndarray:
    """(m,) largest box violation relative to the force scale s_F."""
    v = np.maximum(np.max(np.maximum(_cols(l) - F, F - _cols(u)), axis=0), 0.0)
    return v / force_scale(F, l, u)


def phase1_violation(G: np.ndarray, T: np.ndarray, F: np.ndarray, l: np.ndarray, u: np.ndarray, a: np.ndarray,
                     force_tol: float, th: Thresholds = THRESHOLDS) -> tuple[np.ndarray, np.ndarray]:
    """Condition 3 for rows-last arrays: (relative violation (m,), undetermined muscles (n, m)).

    With r = T − G F, e = a ⊙ r and γ' = Gᵀe (= −γ):

    * **signs**: γ'ᵢ = 0 inside the box, ≤ 0 at a lower and ≥ 0 at an upper bound, each relative to
      pᵢ = Σₖ |Gₖᵢ| aₖ (Σⱼ |Gₖⱼ| s_F + |Tₖ|) (every term of gᵢ·e, in absolute value);
    * **separation**: the plane e·x = h(e) = max over the box of e·G F' has T beyond it unless
      T is attainable; the gap h(e) − e·G F = Σᵢ (uᵢ − Fᵢ) max(γ'ᵢ, 0) + (Fᵢ − lᵢ) max(−γ'ᵢ, 0)
      bounds the least residual, ‖r*‖_a ≥ (1 − gap/‖r‖²_a) ‖r‖_a (‖x‖²_a = Σ aₖxₖ²). A gap below
      half of ‖r‖²_a proves T unattainable (an attainable T has gap ≥ ‖r‖²_a, whatever the scaling),
      so an inaccurate answer to an attainable torque is not certified as ``unattainable``. Each γ'ᵢ
      counts only beyond its rounding, 8 (n + 3) ε pᵢ.

    The violation is the sign violation when the separation holds, else the relative gap (≥ ½).
    A muscle is undetermined (free for phase 2) where |γ'ᵢ| ≤ kkt ‖gᵢ‖‖e‖ plus its rounding."""
    near_l, near_u, pinned = near_bounds(F, l, u, force_tol, th)
    r = T - _torque(G, F)
    e = a[:, None] * r
    gp = _gradient(G, e)
    absG = np.abs(G)
    mag = _torque(absG, np.broadcast_to(force_scale(F, l, u), F.shape)) + np.abs(T)  # (3, m) N·mm
    p = np.maximum(_gradient(absG, a[:, None] * mag), _TINY)  # (n, m)
    sign = np.max(_sign_violation(-gp, near_l, near_u) / p, axis=0, initial=0.0)
    # Each γ'ᵢ carries the rounding of r (cancellation in G F − T), at most ≈ 8 (n + 3) ε pᵢ: only
    # what exceeds it counts towards the gap (with axis weights spanning 1e12, that rounding is
    # the size of the true gradient, and the proof is as strong as floating point allows).
    noise = 2.0 * (F.shape[0] + 3) * np.finfo(float).eps * p
    terms = (_cols(u) - F) * np.maximum(gp - noise, 0.0) + (F - _cols(l)) * np.maximum(-gp - noise, 0.0)
    gap = np.sum(np.where(pinned, 0.0, np.maximum(terms, 0.0)), axis=0)
    r2 = np.sum(e * r, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel_gap = np.where(r2 > 0, gap / np.where(r2 > 0, r2, 1.0), np.inf)
    # Reported on the kkt scale: viol ≤ kkt ⇔ sign ≤ kkt and gap ≤ th.gap.
    viol = np.maximum(sign, rel_gap * (th.kkt / th.gap))
    # Undetermined: γ'ᵢ zero to within kkt of its own scale ‖gᵢ‖‖e‖, or to its rounding.
    gn = np.sqrt(np.sum(G * G, axis=0))
    gn = gn[:, None] if G.ndim == 2 else gn
    scale = gn * np.sqrt(np.sum(e * e, axis=0))
    undetermined = (np.abs(gp) <= th.kkt * scale + noise) & ~pinned
    return viol, undetermined


# ------------------------------------------------------------------ phase 2 (per row)
def _multiplier_violation(G: np.ndarray, wF: np.ndarray, w: np.ndarray, sF: float, rows: np.ndarray,
                          near_l: np.ndarray, near_u: np.ndarray, lin: np.ndarray | None = None) -> float:
    """min over ν of maxᵢ violation(μᵢ)/cᵢ over the muscles ``rows`` (condition 4), one row;
    ``wF`` is W F + c (the objective's gradient), ``lin`` |c| (part of the scale cᵢ) or None.

    ν is first estimated by least squares on the muscles inside their box (scaled by 1/√wᵢ, the
    metric of the objective); cᵢ uses that estimate. If the estimate does not certify (ν not unique:
    fewer than three independent free columns, or sign conditions that need ν's freedom), a small LP
    (HiGHS) finds the ν of least relative violation."""
    idx = np.flatnonzero(rows)
    if idx.size == 0:
        return 0.0
    free = rows & ~near_l & ~near_u
    Gi = G[:, idx]
    f = np.flatnonzero(free)
    src = f if f.size else idx
    sw = np.sqrt(w[src])
    nu0, *_ = np.linalg.lstsq((G[:, src] / sw).T, wF[src] / sw, rcond=None)

    base = w[idx] * sF if lin is None else w[idx] * sF + lin[idx]

    def relviol(nu: np.ndarray) -> float:
        c = base + np.abs(Gi).T @ np.abs(nu)
        mu = wF[idx] - Gi.T @ nu
        v = _sign_violation(mu[:, None], near_l[idx, None], near_u[idx, None])[:, 0]
        return float(np.max(v / np.maximum(c, _TINY)))

    v0 = relviol(nu0)
    if v0 <= THRESHOLDS.kkt:
        return v0
    from scipy.optimize import linprog

    c = np.maximum(base + np.abs(Gi).T @ np.abs(nu0), _TINY)
    A, b = [], []
    for k, i in enumerate(idx):
        g, r = G[:, i] / c[k], wF[i] / c[k]
        if not near_l[i]:  # μ ≤ s c   ⇔  −g·ν − s ≤ −r   (inside, or at the upper bound)
            A.append(np.append(-g, -1.0))
            b.append(-r)
        if not near_u[i]:  # −μ ≤ s c  ⇔  g·ν − s ≤ r    (inside, or at the lower bound)
            A.append(np.append(g, -1.0))
            b.append(r)
    if not A:
        return 0.0
    res = linprog(np.array([0.0, 0.0, 0.0, 1.0]), A_ub=np.array(A), b_ub=np.array(b),
                  bounds=[(None, None)] * 3 + [(0, None)], method="highs")
    if res.status != 0:
        return float("inf")
    return min(v0, relviol(res.x[:3]))


def certify_rows(G: np.ndarray, T: np.ndarray, F: np.ndarray, w: np.ndarray, l: np.ndarray, u: np.ndarray,
                 a: np.ndarray, torque_tol: np.ndarray, force_tol: float,
                 th: Thresholds = THRESHOLDS, linear: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Certificate of N rows, G (N|1, 3, n), T (N, 3), F (N, n); ``torque_tol`` (N,) N·mm absolute;
    l, u (n,) or (N, n) N; ``linear`` c None, (n,) or (N, n) 1/N.

    Attainability is decided here, from the forces: a row is attainable iff ‖G F − T‖ ≤ torque_tol.
    Returns (certificate (N,) dimensionless, attainable (N,), certified (N,)). Non-finite forces are
    never certified."""
    N, n = F.shape
    finite = np.all(np.isfinite(F), axis=1)
    Fc = np.where(finite[:, None], F, 0.0).T  # (n, N)
    Gc = G[0] if G.shape[0] == 1 else np.transpose(G, (1, 2, 0))
    Tc = T.T
    l, u = np.asarray(l, dtype=float), np.asarray(u, dtype=float)
    if l.ndim == 2 or u.ndim == 2:  # per row: both (n, N), rows last
        l, u = np.broadcast_to(l, (N, n)).T, np.broadcast_to(u, (N, n)).T
    cl = None if linear is None else np.broadcast_to(np.asarray(linear, dtype=float), (N, n))
    resid = safe_norm(_torque(Gc, Fc) - Tc, axis=0)
    attainable = resid <= torque_tol
    box = box_violation(Fc, l, u)
    p1, undetermined = phase1_violation(Gc, Tc, Fc, l, u, a, force_tol, th)
    near_l, near_u, pinned = near_bounds(Fc, l, u, force_tol, th)
    sF = force_scale(Fc, l, u)
    torque_rel = resid / (1.0 + safe_norm(Tc, axis=0))
    kkt = np.where(attainable, box, np.maximum(box, p1))
    for i in range(N):
        Gi = Gc if Gc.ndim == 2 else Gc[:, :, i]
        if attainable[i]:
            rows = ~pinned[:, i]
        else:
            rows = undetermined[:, i]
            k = int(rows.sum())
            if k == 0 or (k <= 3 and np.linalg.matrix_rank(Gi[:, rows], tol=1e-9 * np.abs(Gi[:, rows]).max()) == k):
                continue  # G F = τ* fixes the undetermined muscles: the phase-1 solution is unique
        grad = w * Fc[:, i] if cl is None else w * Fc[:, i] + cl[i]
        mv = _multiplier_violation(Gi, grad, w, float(sF[i]), rows, near_l[:, i], near_u[:, i],
                                   None if cl is None else np.abs(cl[i]))
        kkt[i] = max(kkt[i], mv)
    kkt = np.where(finite, kkt, np.inf)
    ok = finite & (kkt <= th.kkt)
    cert = np.where(attainable, np.maximum(kkt, torque_rel), kkt)
    return cert, attainable & finite, ok


def kkt_violation(
    G: np.ndarray,
    T: np.ndarray,
    F: np.ndarray,
    w: np.ndarray,
    l: np.ndarray,
    u: np.ndarray,
    axis_weights: np.ndarray | None = None,
    *,
    attainable: bool = True,
    tol: float = 1e-9,
    linear: np.ndarray | None = None,
) -> float:
    """Certificate of one row (G (3, n), T (3,), F (n,)): the largest relative violation of the
    optimality conditions (module doc); ``linear`` c (n,) 1/N the objective's linear term (none by
    default). ``attainable`` says which problem F claims to solve
    (the torque term counts relative to 1 + ‖T‖); ``tol`` is the force tolerance (N) for at-bound."""
    a = np.ones(3) if axis_weights is None else np.asarray(axis_weights, dtype=float)
    T = np.asarray(T, dtype=float)
    tt = np.array([np.inf if attainable else 0.0])
    cert, att, _ = certify_rows(np.asarray(G, float)[None], T[None], np.asarray(F, float)[None], w, l, u, a, tt, tol,
                                linear=None if linear is None else np.asarray(linear, dtype=float))
    return float(cert[0])
