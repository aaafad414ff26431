"""QP backends, public tier 2: the bounded-QP solvers behind ``nonnegative_qp``/``min_activation``.

:data:`ALL_BACKENDS` every backend name the library knows, :func:`available_backends` those whose
imports succeed (also :func:`allocator.backends`), :func:`solve_row_with` one backend's single-row
lexicographic solve (used by the benchmarks' baselines), :func:`worker_count` the engine's threads.
"""

from .formulations._qp_backends import ALL_BACKENDS, available_backends, solve_row_with
from .formulations._qp_engine import worker_count

__all__ = ["ALL_BACKENDS", "available_backends", "solve_row_with", "worker_count"]
