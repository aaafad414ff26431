"""QP backends, public tier 2: the bounded-QP solvers behind ``nonnegative_qp``/``min_activation``.

:data:`ALL_BACKENDS` every backend name the library knows, :data:`ALIASES` accepted former names, :func:`available_backends` those whose
imports succeed (also :func:`allocator.backends`), :func:`solve_row_with` one backend's single-row
lexicographic solve (used by the benchmarks' baselines), :func:`worker_count` the engine's threads,
:func:`fast_path_accepts` whether one :func:`allocator.allocate` call takes the small-problem fast path,
:func:`warm_up` loads (on a machine's first run: compiles) the engine's compiled kernels ahead of use,
:func:`kernel_report` says how they were obtained (loaded, compiled, where the cache is).
``python -m allocator.solvers`` runs :func:`warm_up` and prints that (``make install``, the image build).
"""

from ._api import fast_path_accepts
from ._warmup import kernel_report, warm_up

from .formulations._qp_backends import ALIASES, ALL_BACKENDS, available_backends, solve_row_with
from .formulations._qp_engine import worker_count

__all__ = ["ALIASES", "ALL_BACKENDS", "available_backends", "fast_path_accepts", "kernel_report", "solve_row_with",
           "warm_up", "worker_count"]


if __name__ == "__main__":
    from ._warmup import main

    main()
