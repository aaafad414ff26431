"""What one solve costs: CPU seconds and peak memory, declared by each strategy next to its algorithm.

A strategy's :meth:`~allocator.formulations.Strategy.cost` turns (rows, muscles, its own options)
into a :class:`Cost`; the service's gate (``service/costs.py``) reads nothing else to refuse a request,
to choose between solving on its event loop and in a solver process, and to word its budget message.
The declarations are upper estimates: their constants are fitted by ``python -m benchmarks.costs``
(measured CPU seconds and peak memory per case in a fresh process, printed next to the declaration,
with the ratio) and rounded up. Combinatorial methods declare their growth with the muscle count n
(subsets C(n, k), vertices 3ⁿ) instead of a per-row figure that holds for six muscles only.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

__all__ = ["Cost", "FIXED_S", "FIXED_BYTES", "result_bytes", "subsets_up_to"]

#: Fixed CPU time of one library call (option resolution, G(gaze), diagnostics set-up), s.
FIXED_S = 1.5e-3
#: Fixed working memory of one library call (G, the engine's work arrays for a small batch), bytes.
FIXED_BYTES = 4 << 20


@dataclass(frozen=True)
class Cost:
    """An upper estimate of one library call: ``cpu_s`` CPU seconds on one core and ``peak_bytes``
    of memory above what the process held before it (the result included)."""

    cpu_s: float
    peak_bytes: int

    def then(self, other: Cost) -> Cost:
        """Two calls one after the other: their times add, their peaks do not (the first is freed)
        except for the first result, which is kept (counted once, by the caller, as an upper bound:
        the larger peak plus the smaller)."""
        return Cost(self.cpu_s + other.cpu_s, max(self.peak_bytes, other.peak_bytes) + min(self.peak_bytes, other.peak_bytes))


def result_bytes(n_rows: int, n_muscles: int) -> int:
    """Memory of one :class:`~allocator.BatchResult` and the arrays that build it, bytes: per row about
    14 float arrays of the muscle count (forces, tensions, null-space forces, bound codes, G products,
    the engine's iterates) and 24 of 3 or 1 numbers (torques, residuals, diagnostics, statuses)."""
    return int(n_rows * (14 * n_muscles + 24) * 8)


def subsets_up_to(n: int, k: int) -> int:
    """Σ_{j ≤ k} C(n, j): the supports an enumeration by increasing size visits up to size k."""
    return sum(comb(n, j) for j in range(0, min(n, k) + 1))
