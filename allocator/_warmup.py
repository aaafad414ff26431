"""Loading the compiled kernels ahead of the first request.

The engine's row kernels (:mod:`.formulations._qp_kernel`, :mod:`.formulations._diagnostics`) and
G(gaze) (:mod:`._moment_kernel`) are compiled by numba the first time they run on a machine (10–30 s)
and cached (where: :func:`allocator._compiled.cache_plan`); a new process then loads them from that
cache. Either cost falls on the first request that needs them unless :func:`warm_up` has run: the
service calls it at start-up, ``make install`` and the container image build run it
(``python -m allocator.solvers``) so that no user waits for a compile.
"""

from __future__ import annotations

import sys
import time

__all__ = ["warm_up", "kernel_report"]


def warm_up() -> float:
    """Run every compiled kernel once on small requests (the one-request fast path, a shared-gaze
    batch, a per-row-gaze batch, an unattainable torque, a causal sequence with limits); returns the seconds it took."""
    from ._api import allocate, allocate_batch
    from ._model import EyeModel

    t0 = time.perf_counter()
    model = EyeModel.default()
    allocate([0.0, 1.0, 0.0], model=model)
    allocate_batch([[0.0, 1.0, 0.0], [0.5, -1.0, 2.0]] * 16, model=model)
    allocate_batch([[0.0, 1.0, 0.0], [500.0, 0.0, 0.0]] * 16, gazes=[[10.0, 5.0], [-20.0, 0.0]] * 16, model=model)
    # the temporal allocation's kernels (the causal loop, its box and limit codes; an unattainable step)
    from .temporal import allocate_sequence

    allocate_sequence([[0.0, 1.0, 0.0], [0.5, -1.0, 2.0], [500.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                      gazes=[[10.0, 5.0], [-20.0, 0.0], [0.0, 0.0], [5.0, 5.0]], dt_s=1e-3, model=model,
                      smoothing=1.0, rate_limit_N_per_s=50.0, activation_ms="upat")
    return time.perf_counter() - t0


def kernel_report() -> str:
    """What this process's compiled kernels cost so far, in one phrase for a log line: how many were
    loaded from the cache and how many compiled, and where the cache is (or why there is none), e.g.
    ``7 loaded from cache, 0 compiled; build-time cache copied to /tmp/eye-alloc-numba-43210``."""
    from numba.core.registry import CPUDispatcher

    from ._compiled import cache_plan

    seen: set[int] = set()
    loaded = compiled = 0
    for name, module in list(sys.modules.items()):
        if module is None or not (name == "allocator" or name.startswith("allocator.")):
            continue
        for value in list(vars(module).values()):
            if isinstance(value, CPUDispatcher) and id(value) not in seen:
                seen.add(id(value))
                stats = value.stats
                loaded += sum(stats.cache_hits.values())
                # A signature loaded from the cache is not also compiled; inlined helpers never run on
                # their own, so they count nowhere.
                compiled += sum(stats.cache_misses.values())
    return f"{loaded} loaded from cache, {compiled} compiled; {cache_plan().describe()}"


def main() -> None:
    """``python -m allocator.solvers``: compile (or load) the kernels now and say so on the terminal."""
    print("eye-alloc: preparing the compiled kernels (a first run on this machine compiles them: 10-30 s)...",
          file=sys.stderr, flush=True)
    seconds = warm_up()
    print(f"eye-alloc: compiled kernels ready in {seconds:.1f} s ({kernel_report()})", file=sys.stderr, flush=True)
