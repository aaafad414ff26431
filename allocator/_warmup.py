"""Loading the compiled kernels ahead of the first request.

The engine's row kernels (:mod:`.formulations._qp_kernel`, :mod:`.formulations._diagnostics`) are
compiled by numba the first time they run on a machine (about 10 s) and cached next to their source
(or in ``NUMBA_CACHE_DIR``); a new process then loads them from that cache (about 0.5 s). Either cost
falls on the first request that needs them unless :func:`warm_up` has run: the service calls it at
start-up, the container image runs it while it is built.
"""

from __future__ import annotations

import time

__all__ = ["warm_up"]


def warm_up() -> float:
    """Run every compiled kernel once on small requests (the one-request fast path, a shared-gaze
    batch, a per-row-gaze batch, an unattainable torque); returns the seconds it took."""
    from ._api import allocate, allocate_batch
    from ._model import EyeModel

    t0 = time.perf_counter()
    model = EyeModel.default()
    allocate([0.0, 1.0, 0.0], model=model)
    allocate_batch([[0.0, 1.0, 0.0], [0.5, -1.0, 2.0]] * 16, model=model)
    allocate_batch([[0.0, 1.0, 0.0], [500.0, 0.0, 0.0]] * 16, gazes=[[10.0, 5.0], [-20.0, 0.0]] * 16, model=model)
    return time.perf_counter() - t0
