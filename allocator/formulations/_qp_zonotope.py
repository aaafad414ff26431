"""The certificate of the facet solutions of unattainable rows (the engine's kernel computes them:
:func:`._qp_kernel._facet_project`).

Phase 1 (least torque error Σ aₖ (G F − T)ₖ², A = diag(a)) is the A-metric projection τ* of T onto
the attainable zonotope Z = {G F : l ≤ F ≤ u}. When the geometry is in *general position* (rank 3,
no two columns parallel, no three coplanar) every facet is a parallelogram: for the pair (i, j) and
sign s, the muscles k ≠ i, j sit at uₖ where s cᵢⱼ·gₖ > 0 (cᵢⱼ = gᵢ × gⱼ) and at lₖ otherwise, and
Fᵢ, Fⱼ range over their boxes; τ* is the closest of the per-facet projections.

Phase 2 (least effort among phase-1 solutions): in general position at most two muscles have
gᵢ·d = 0 for the phase-1 gradient d = A(τ* − T) ≠ 0, and their columns are independent, so the
forces producing τ* with the phase-1 bound pattern are unique — the facet parameters already are
the lexicographic solution, whatever the weights and linear term. :func:`certify_unattainable`
checks exactly those conditions; rows that fail it are left to the reference.
"""

from __future__ import annotations

import numpy as np

from .._certify import box_violation, phase1_violation

__all__ = ["certify_unattainable", "GENERAL_POSITION_TOL"]

#: Relative size below which a cross product (parallel pair) of moment columns counts as degenerate.
GENERAL_POSITION_TOL = 1e-9


def certify_unattainable(
    G: np.ndarray, T: np.ndarray, F: np.ndarray, l: np.ndarray, u: np.ndarray, a: np.ndarray, force_tol: float
) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised certificate of lexicographic solutions, G (3, n) or (3, n, m), T (3, m), F (n, m).

    The certificate's phase-1 and box conditions (:func:`allocator._certify.phase1_violation`, one set
    of thresholds); phase 2 holds when the muscles phase 1 leaves undetermined have independent
    columns (at most two here, not parallel): then the forces producing G F with the other muscles at
    their bounds are unique, hence of least effort. Returns (violation (m,), phase-2 unique (m,) bool).
    """
    shared = G.ndim == 2
    viol, undetermined = phase1_violation(G, T, F, l, u, a, force_tol)
    viol = np.maximum(viol, box_violation(F, l, u))
    gn = np.sqrt(np.sum(G * G, axis=0))[:, None] if shared else np.sqrt(np.einsum("anm,anm->nm", G, G))
    cnt = undetermined.sum(axis=0)
    unique = cnt <= 1
    two = np.flatnonzero(cnt == 2)
    if two.size:
        # Two undetermined muscles: independent iff their columns are not parallel.
        sub = undetermined[:, two]
        first = np.argmax(sub, axis=0)
        second = sub.shape[0] - 1 - np.argmax(sub[::-1], axis=0)
        cols = np.arange(two.size)
        if shared:
            gi, gj = G[:, first], G[:, second]
            ni, nj = gn[first, 0], gn[second, 0]
        else:
            Gc = G[:, :, two]
            gi, gj = Gc[:, first, cols], Gc[:, second, cols]
            ni, nj = gn[first, two], gn[second, two]
        cr = np.sqrt(np.sum(np.cross(gi, gj, axis=0) ** 2, axis=0))
        unique[two] = cr > GENERAL_POSITION_TOL * ni * nj
    return viol, unique
