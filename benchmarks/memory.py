"""Peak memory of one ``allocate_batch`` call, measured in a fresh subprocess.

``python -m benchmarks.memory N [case]`` prints one JSON object (MiB): the process's resident set
before the call and its peak during the call (the kernel's high-water mark ``VmHWM``, reset just
before the call through ``/proc/self/clear_refs`` so the generation of the requests does not count;
it includes the interpreter, numpy and the request arrays), and the peak of Python-traced
allocations during the call (``tracemalloc``; numpy reports its array buffers to it).
"""

from __future__ import annotations

import json
import resource
import sys
import time
import tracemalloc


def _rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: KiB


def _status_mib(key: str) -> float | None:
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


def _reset_peak() -> bool:
    """Reset the kernel's peak-RSS counter (Linux ≥ 4.0); False if not possible."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


def measure(N: int, case: str = "feasible") -> dict:
    from allocator import EyeModel, allocate_batch

    from .workload import workloads

    import gc

    model = EyeModel.default()
    wl = workloads(model, N, cases=(case,))[case]
    torques, gazes = wl.torques.copy(), None if wl.gazes is None else wl.gazes.copy()
    del wl
    allocate_batch(torques[:1000], gazes=None if gazes is None else gazes[:1000], model=model)  # imports, caches
    gc.collect()
    hwm_reset = _reset_peak()
    before = _status_mib("VmRSS") or _rss_mib()
    t0 = time.perf_counter()
    r = allocate_batch(torques, gazes=gazes, model=model)
    elapsed = time.perf_counter() - t0
    peak = _status_mib("VmHWM") if hwm_reset else _rss_mib()
    n_ref = int(r.n_reference)
    del r
    gc.collect()
    # A second call under tracemalloc: the call's own allocations (slower, so not the timed one).
    tracemalloc.start()
    r = allocate_batch(torques, gazes=gazes, model=model)
    _, traced = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return {
        "n": N,
        "case": case,
        "rss_before_call_mib": before,
        "rss_peak_during_call_mib": peak,
        "peak_is_per_call": hwm_reset,
        "traced_peak_during_call_mib": traced / 2**20,
        "elapsed_s": elapsed,
        "n_reference": n_ref,
    }


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000
    case = sys.argv[2] if len(sys.argv) > 2 else "feasible"
    print(json.dumps(measure(n, case)))
