"""The bounded QP as a typed problem and solution (the shape of qpsolvers' ``Problem`` → backend →
``Solution``), shared by every backend, the reference solver and the certificate.

Per row r (G (3, n) mm, λ-scaled; T (3,) N·mm; F (n,) N in LR-equivalent newtons)::

    phase 1   τ* = G F* with F* ∈ argmin Σₖ aₖ (G F − T)ₖ²   s.t.  l ≤ F ≤ u
    phase 2   minimise ½ Σᵢ wᵢ Fᵢ²   s.t.  G F = τ*,  l ≤ F ≤ u

(τ* = T exactly when T is attainable, i.e. when the least residual is within the torque tolerance).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .._certify import safe_norm, torque_tolerance

__all__ = ["BoundedQP", "QPSolution", "Tolerances"]


@dataclass(frozen=True)
class Tolerances:
    """The tolerances of one solve, each named for what it is.

    ``torque_rel``: a torque is attainable when some admissible F has ‖G F − T‖ ≤ torque_rel × ‖T‖
    (dimensionless; N·mm over N·mm) plus rounding (:func:`allocator._certify.torque_tolerance`). ``force_N``: distance (N) within which a muscle counts as at its
    bound (and, for the result, as inactive). The certificate's own thresholds are fixed
    (:data:`allocator._certify.THRESHOLDS`)."""

    torque_rel: float = 1e-9
    force_N: float = 1e-9

    @classmethod
    def from_strategy(cls, tolerance: float) -> Tolerances:
        """The strategy option ``tolerance`` sets both (it is documented as both)."""
        return cls(torque_rel=tolerance, force_N=tolerance)


@dataclass(frozen=True, eq=False)
class BoundedQP:
    """N rows of the bounded QP. ``G`` (N, 3, n) per row or (1, 3, n) shared, mm; ``T`` (N, 3) N·mm;
    ``weights`` w (n,) 1/N²; ``lower``/``upper`` (n,) N; ``axis_weights`` a (3,) 1/(N·mm)²."""

    G: np.ndarray
    T: np.ndarray
    weights: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    axis_weights: np.ndarray
    tolerances: Tolerances = field(default_factory=Tolerances)

    @property
    def n_rows(self) -> int:
        return int(self.T.shape[0])

    @property
    def n_muscles(self) -> int:
        return int(self.G.shape[2])

    @property
    def shared(self) -> bool:
        return self.G.shape[0] == 1

    @cached_property
    def torque_scale(self) -> np.ndarray:
        """(N,) 1 + ‖T‖ (N·mm), computed without overflow (once per problem)."""
        return 1.0 + safe_norm(self.T, axis=1)

    @cached_property
    def torque_tol(self) -> np.ndarray:
        """(N,) absolute torque tolerance, N·mm: torque_rel × ‖T‖ plus the rounding of G l
        (:func:`allocator._certify.torque_tolerance`; scale-aware: a direction's attainability does
        not depend on its magnitude)."""
        rounding = 0.0
        if np.any(self.lower):
            rounding = 100 * np.finfo(float).eps * (np.sqrt(np.sum(self.G * self.G, axis=1)) @ np.abs(self.lower))
        return torque_tolerance(self.torque_scale - 1.0, self.tolerances.torque_rel, rounding)

    def G_row(self, i: int) -> np.ndarray:
        return self.G[0] if self.shared else self.G[i]

    def row(self, i: int) -> BoundedQP:
        """Row i as a one-row problem."""
        return BoundedQP(self.G_row(i)[None], self.T[i][None], self.weights, self.lower, self.upper,
                         self.axis_weights, self.tolerances)

    def subset(self, rows: np.ndarray) -> BoundedQP:
        """The rows ``rows`` (indices) as a problem of their own."""
        G = self.G if self.shared else self.G[rows]
        return BoundedQP(G, self.T[rows], self.weights, self.lower, self.upper, self.axis_weights, self.tolerances)

    def restricted(self, upper: np.ndarray, rows: np.ndarray | None = None, T: np.ndarray | None = None) -> BoundedQP:
        """The same problem with other upper bounds (rows ``rows``, torques ``T``): supports in min_activation."""
        G = self.G if (rows is None or self.shared) else self.G[rows]
        TT = (self.T if rows is None else self.T[rows]) if T is None else T
        return BoundedQP(G, TT, self.weights, self.lower, upper, self.axis_weights, self.tolerances)


@dataclass
class QPSolution:
    """A backend's answer for N rows. ``forces`` (N, n) N; ``attainable`` (N,); ``certificate`` (N,)
    dimensionless (see :mod:`allocator._certify`; NaN where not checked); ``solved`` (N,): certified
    here (rows that are not are for the caller to re-solve); ``backend`` (N,) who answered."""

    forces: np.ndarray
    attainable: np.ndarray
    certificate: np.ndarray
    solved: np.ndarray
    backend: np.ndarray
    n_reference: int = 0

    @classmethod
    def empty(cls, N: int, n: int, label: str) -> QPSolution:
        lab = np.empty(N, dtype=object)
        lab.fill(label)
        return cls(np.zeros((N, n)), np.ones(N, dtype=bool), np.full(N, np.nan), np.zeros(N, dtype=bool), lab)
