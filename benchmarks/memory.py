"""Peak memory of one ``allocate_batch`` call, measured in a fresh subprocess.

``python -m benchmarks.memory N [case]`` prints one JSON object: the process's peak resident set
size before and after the call (``resource.getrusage``, includes the interpreter, numpy and the
request arrays) and the peak of Python-traced allocations during the call (``tracemalloc``; numpy
reports its array buffers to it), all in MiB.
"""

from __future__ import annotations

import json
import resource
import sys
import time
import tracemalloc


def _rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: KiB


def measure(N: int, case: str = "feasible") -> dict:
    from allocator import EyeModel, allocate_batch

    from .workload import workloads

    model = EyeModel.default()
    wl = workloads(model, N)[case]
    torques, gazes = wl.torques.copy(), None if wl.gazes is None else wl.gazes.copy()
    del wl
    allocate_batch(torques[:1000], gazes=None if gazes is None else gazes[:1000])  # imports, caches
    before = _rss_mib()
    tracemalloc.start()
    t0 = time.perf_counter()
    r = allocate_batch(torques, gazes=gazes)
    elapsed = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    after = _rss_mib()
    return {
        "n": N,
        "case": case,
        "rss_peak_before_mib": before,
        "rss_peak_after_mib": after,
        "rss_peak_increase_mib": after - before,
        "traced_peak_during_call_mib": peak / 2**20,
        "elapsed_s_under_tracemalloc": elapsed,
        "n_reference": int(r.n_reference),
    }


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000
    case = sys.argv[2] if len(sys.argv) > 2 else "feasible"
    print(json.dumps(measure(n, case)))
