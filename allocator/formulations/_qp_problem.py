"""The bounded QP as a typed problem and solution (the shape of qpsolvers' ``Problem`` → backend →
``Solution``), shared by every backend, the reference solver and the certificate.

Per row r (G (3, n) mm, λ-scaled; T (3,) N·mm; F (n,) N in LR-equivalent newtons)::

    phase 1   τ* = G F* with F* ∈ argmin Σₖ aₖ (G F − T)ₖ²   s.t.  l ≤ F ≤ u
    phase 2   minimise ½ Σᵢ wᵢ Fᵢ² + Σᵢ cᵢ Fᵢ   s.t.  G F = τ*,  l ≤ F ≤ u

(τ* = T exactly when T is attainable, i.e. when the least residual is within the torque tolerance).
The bounds l, u and the linear term c (1/N: cᵀF is dimensionless like ½ FᵀWF with w in 1/N²) may
be one for all rows or one per row — e.g. rate limits around the previous sample's forces, or a
pull towards them (c = −W F_prev gives ½ (F − F_prev)ᵀW(F − F_prev) up to a constant).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .._certify import safe_norm

__all__ = ["BoundedQP", "QPSolution", "Tolerances"]


@dataclass(frozen=True)
class Tolerances:
    """The tolerances of one solve, each named for what it is.

    ``torque_rel``: a torque is attainable when some admissible F has ‖G F − T‖ ≤ torque_rel × (1 + ‖T‖)
    (dimensionless; N·mm over N·mm). ``force_N``: distance (N) within which a muscle counts as at its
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
    ``weights`` w (n,) 1/N²; ``lower``/``upper`` (n,) shared or (N, n) per row, N; ``axis_weights``
    a (3,) 1/(N·mm)²; ``linear`` c None (zero), (n,) or (N, n), 1/N (objective ½ FᵀWF + cᵀF)."""

    G: np.ndarray
    T: np.ndarray
    weights: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    axis_weights: np.ndarray
    tolerances: Tolerances = field(default_factory=Tolerances)
    linear: np.ndarray | None = None

    def __post_init__(self) -> None:
        N, n = self.T.shape[0], self.G.shape[2]
        for name in ("lower", "upper", "linear"):
            x = getattr(self, name)
            if x is None:
                continue
            x = np.asarray(x, dtype=float)
            if x.shape not in ((n,), (N, n)):
                raise ValueError(f"BoundedQP.{name} must be ({n},) or ({N}, {n}), got {x.shape}")
            object.__setattr__(self, name, x)
        if self.linear is not None and not np.any(self.linear):
            object.__setattr__(self, "linear", None)  # an all-zero linear term is no linear term

    @property
    def n_rows(self) -> int:
        return int(self.T.shape[0])

    @property
    def n_muscles(self) -> int:
        return int(self.G.shape[2])

    @property
    def shared(self) -> bool:
        return self.G.shape[0] == 1

    @property
    def per_row_bounds(self) -> bool:
        """True when ``lower`` or ``upper`` is one per row ((N, n))."""
        return self.lower.ndim == 2 or self.upper.ndim == 2

    @property
    def extended(self) -> bool:
        """Per-row bounds or a linear term: the problem the facet enumeration of a shared attainable set
        (:mod:`._qp_zonotope`) does not cover."""
        return self.per_row_bounds or self.linear is not None

    @cached_property
    def torque_scale(self) -> np.ndarray:
        """(N,) 1 + ‖T‖ (N·mm), computed without overflow (once per problem)."""
        return 1.0 + safe_norm(self.T, axis=1)

    @cached_property
    def torque_tol(self) -> np.ndarray:
        """(N,) absolute torque tolerance, N·mm: torque_rel × (1 + ‖T‖)."""
        return self.tolerances.torque_rel * self.torque_scale

    def G_row(self, i: int) -> np.ndarray:
        return self.G[0] if self.shared else self.G[i]

    def lower_row(self, i: int) -> np.ndarray:
        """(n,) lower bounds of row i, N."""
        return self.lower if self.lower.ndim == 1 else self.lower[i]

    def upper_row(self, i: int) -> np.ndarray:
        """(n,) upper bounds of row i, N."""
        return self.upper if self.upper.ndim == 1 else self.upper[i]

    def linear_row(self, i: int) -> np.ndarray:
        """(n,) linear term of row i, 1/N (zeros when there is none)."""
        if self.linear is None:
            return np.zeros(self.n_muscles)
        return self.linear if self.linear.ndim == 1 else self.linear[i]

    def bounds_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) both (n,) when shared, else both (N, n), N (for the vectorised certificate)."""
        if not self.per_row_bounds:
            return self.lower, self.upper
        N, n = self.n_rows, self.n_muscles
        return np.broadcast_to(self.lower, (N, n)), np.broadcast_to(self.upper, (N, n))

    def _take(self, x: np.ndarray | None, rows) -> np.ndarray | None:
        return x if (x is None or x.ndim == 1) else x[rows]

    def row(self, i: int) -> BoundedQP:
        """Row i as a one-row problem."""
        return self.subset(np.array([i]))

    def subset(self, rows: np.ndarray) -> BoundedQP:
        """The rows ``rows`` (indices) as a problem of their own."""
        G = self.G if self.shared else self.G[rows]
        return BoundedQP(G, self.T[rows], self.weights, self._take(self.lower, rows), self._take(self.upper, rows),
                         self.axis_weights, self.tolerances, self._take(self.linear, rows))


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
