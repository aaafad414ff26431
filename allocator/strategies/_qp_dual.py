"""Vectorised exact solver for the bounded minimum-effort QP (the project's own ``active_set`` backend).

    minimise ½ Σ wᵢ Fᵢ²   subject to  G F = T,  l ≤ F ≤ u        (per row; G (N|1, 3, n))

Its dual in ν ∈ R³ is concave and piecewise quadratic; the primal solution is F(ν) = clip(W⁻¹Gᵀν, l, u)
(this choice makes stationarity, dual feasibility and complementarity hold by construction). What is left
is the piecewise-linear equation r(ν) = G F(ν) − T = 0, solved by a damped semi-smooth Newton method
on all rows at once: ν ← ν − t J⁻¹ r with J = G_S W_S⁻¹ G_Sᵀ over the free muscles S and t from an Armijo
search on the dual. Once the free set is the optimal one, the Newton step is the exact solution of that
piece's linear KKT system (the active-set identification is what is iterated). The certificate of a row
is ‖r(ν)‖ (N·mm): with it below tolerance every KKT condition holds. Rows that do not reach it (torques
outside the attainable set, or degenerate boundary cases) are reported unconverged for the caller to
hand to the reference solver.
"""

from __future__ import annotations

import numpy as np

__all__ = ["dual_newton"]

_ARMIJO = 1e-4
_STEPS = 0.5 ** np.arange(0, 30)


def _forces(G: np.ndarray, nu: np.ndarray, winv: np.ndarray, l: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    z = np.einsum("Nik,Ni->Nk", G, nu) * winv
    return np.clip(z, l, u), z


def _dual_value(G: np.ndarray, T: np.ndarray, nu: np.ndarray, w: np.ndarray, F: np.ndarray) -> np.ndarray:
    return 0.5 * np.einsum("Nk,k,Nk->N", F, w, F) - np.einsum("Ni,Ni->N", nu, np.einsum("Nik,Nk->Ni", G, F) - T)


def dual_newton(
    G: np.ndarray,
    T: np.ndarray,
    w: np.ndarray,
    l: np.ndarray,
    u: np.ndarray,
    tol: np.ndarray,
    max_iter: int = 60,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solve every row; returns (F (N, n), residual norm (N,) N·mm, converged (N,) bool).

    ``tol`` (N,) is the absolute torque tolerance per row (N·mm).
    """
    N, n = T.shape[0], w.shape[0]
    Gfull = np.broadcast_to(G, (N, 3, n))
    winv = 1.0 / w
    M = np.einsum("Nik,k,Njk->Nij", G, winv, G)
    # Start from the unconstrained minimum-effort multiplier; the tiny ridge keeps rank-deficient
    # geometries (all moments in a plane or on a line) solvable.
    ridge = 1e-12 * np.trace(M, axis1=1, axis2=2)[:, None, None] * np.eye(3)
    nu = np.linalg.solve(np.broadcast_to(M + ridge, (N, 3, 3)), T[..., None])[..., 0]
    F = np.empty((N, n))
    resn = np.full(N, np.inf)
    done = np.zeros(N, dtype=bool)
    idx = np.arange(N)
    eye = np.eye(3)
    for _ in range(max_iter):
        Gi = Gfull[idx]
        Ti = T[idx]
        nui = nu[idx]
        Fi, z = _forces(Gi, nui, winv, l, u)
        r = np.einsum("Nik,Nk->Ni", Gi, Fi) - Ti
        rn = np.linalg.norm(r, axis=1)
        ok = rn <= tol[idx]
        F[idx[ok]] = Fi[ok]
        resn[idx[ok]] = rn[ok]
        done[idx[ok]] = True
        keep = ~ok
        if not keep.any():
            break
        idx, Gi, Ti, nui, Fi, z, r, rn = idx[keep], Gi[keep], Ti[keep], nui[keep], Fi[keep], z[keep], r[keep], rn[keep]
        F[idx] = Fi
        resn[idx] = rn
        free = (z > l) & (z < u)
        J = np.einsum("Nik,Nk,Njk->Nij", Gi, free * winv, Gi)
        # A free set that spans fewer than three torque axes leaves J singular; a relative
        # Levenberg term keeps the step defined without changing the exact piece solution much.
        scale = np.trace(np.broadcast_to(M, (N, 3, 3))[idx], axis1=1, axis2=2)[:, None, None]
        sing = np.linalg.cond(J) > 1e12
        J = J + np.where(sing[:, None, None], 1e-10 * scale * eye, 0.0)
        step = -np.linalg.solve(J, r[..., None])[..., 0]
        d0 = _dual_value(Gi, Ti, nui, w, Fi)
        slope = -np.einsum("Ni,Ni->N", r, step)  # ∇d·Δν with ∇d = −r
        accepted = np.zeros(idx.size, dtype=bool)
        new_nu = nui.copy()
        for t in _STEPS:
            pending = ~accepted
            if not pending.any():
                break
            cand = nui[pending] + t * step[pending]
            Fc, _ = _forces(Gi[pending], cand, winv, l, u)
            dc = _dual_value(Gi[pending], Ti[pending], cand, w, Fc)
            good = dc >= d0[pending] + _ARMIJO * t * slope[pending] - 1e-15 * np.abs(d0[pending])
            pidx = np.flatnonzero(pending)
            new_nu[pidx[good]] = cand[good]
            accepted[pidx[good]] = True
        new_nu[~accepted] = nui[~accepted] + _STEPS[-1] * step[~accepted]
        nu[idx] = new_nu
    return F, resn, done
