"""Timing helpers: best-of-k wall-clock times (``time.perf_counter``) of a callable.

The machine may be shared, so every figure is the minimum over repeats (the least disturbed run) and
the median is kept next to it in the JSON. Repeats adapt to the cost: at least ``min_reps``, and more
until ``budget_s`` seconds are spent (at most ``max_reps``).
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass


@dataclass
class Timing:
    best_s: float
    median_s: float
    reps: int
    n: int  # requests per call

    @property
    def us_per_request(self) -> float:
        return self.best_s / self.n * 1e6

    @property
    def requests_per_s(self) -> float:
        return self.n / self.best_s

    def to_dict(self) -> dict:
        d = asdict(self)
        d.update(us_per_request=self.us_per_request, requests_per_s=self.requests_per_s,
                 median_us_per_request=self.median_s / self.n * 1e6)
        return d


def best_of(fn: Callable[[], object], n: int, *, min_reps: int = 3, max_reps: int = 200, budget_s: float = 1.0,
            warmup: int = 1) -> Timing:
    """Time ``fn`` (which handles ``n`` requests per call)."""
    for _ in range(warmup):
        fn()
    times: list[float] = []
    spent = 0.0
    while len(times) < min_reps or (spent < budget_s and len(times) < max_reps):
        t0 = time.perf_counter()
        fn()
        dt = time.perf_counter() - t0
        times.append(dt)
        spent += dt
    return Timing(min(times), statistics.median(times), len(times), n)
