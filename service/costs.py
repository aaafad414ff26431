"""Cheap limits and the per-request cost estimate, computed from the parsed JSON *before* validation.

Every check here is O(1) in the body (it reads lengths and a few option values, never the rows), so
a request over a limit is refused before the service spends time proportional to what it sent.

The solve's price is the strategy's own declaration (:meth:`allocator.formulations.Strategy.cost`:
CPU seconds and peak memory from rows, muscles and its options; this module names no strategy, and
a plug-in strategy registered at run time is priced by its own). The service adds what it spends
itself — the JSON of the request and of the answer, per row — and then:

* refuses (422 ``over_cost_budget``) a request estimated above COST_BUDGET_S CPU seconds or above
  MEMORY_BUDGET_BYTES of memory, naming the limit and how many rows would fit;
* solves on the event loop only what is estimated at most :data:`INLINE_S` and
  :data:`INLINE_BYTES` (a thread or process hop would cost more than the solve), everything else in
  a killable solver process whose address space is capped (:mod:`service.solver_pool`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from allocator import AllocatorError
from allocator.formulations import DEFAULT_STRATEGY, STRATEGIES, Strategy
from allocator.recording import recording_cost
from allocator.temporal import sequence_cost

from .errors import BatchTooLarge, InputError

__all__ = ["Estimate", "estimate", "INLINE_S", "INLINE_BYTES", "OverBudget", "service_bytes"]

#: Estimated CPU time below which a request is solved on the event loop, s.
INLINE_S = 4e-3
#: Estimated memory below which a request may be solved on the event loop, bytes.
INLINE_BYTES = 16 << 20
#: The service's own CPU per row: JSON parse, validation, serialisation of the answer, s.
SERVICE_ROW_S = 1e-5
#: /v1/hold: the physiology curves and the tissue torque around one solve, s.
HOLD_EXTRA_S = 3e-3
#: Muscle count when a request names a bundled model (every bundled model has the six).
BUNDLED_MUSCLES = 6


class OverBudget(InputError):
    """The request's estimate is above COST_BUDGET_S or MEMORY_BUDGET_BYTES (422 ``over_cost_budget``)."""

    error = "over_cost_budget"


@dataclass(frozen=True)
class Estimate:
    """A request's estimate: ``seconds`` of CPU and ``peak_bytes`` of memory for ``rows`` rows on an
    ``muscles``-muscle model (the strategies' declarations plus the service's own JSON work)."""

    seconds: float
    peak_bytes: int
    rows: int
    muscles: int

    @property
    def inline(self) -> bool:
        return self.seconds <= INLINE_S and self.peak_bytes <= INLINE_BYTES


# The former name of the estimate (kept for callers that annotate with it).
Cost = Estimate


def service_bytes(kind: str, rows: int, muscles: int, entries: int = 1) -> int:
    """The service's own memory per request: the parsed and validated request (Python floats, ~0.5 KB
    per row with a gaze) and the answer's JSON (~25 bytes per number; a compare answer is per-row
    objects, ~20 numbers and names per muscle per entry)."""
    request = rows * 600
    if kind == "compare":
        return request + rows * entries * (40 * muscles + 400) * 25
    return request + rows * (5 * muscles + 12) * 25 * 2


def _len(v: Any) -> int:
    return len(v) if isinstance(v, (list, dict)) else 0


def _muscles(body: dict[str, Any]) -> int:
    model = body.get("model")
    if isinstance(model, dict):
        return max(1, _len(model.get("muscles")))
    return BUNDLED_MUSCLES


def strategy_cost(name: Any, options: Any, rows: int, muscles: int) -> tuple[float, int]:
    """(CPU s, peak bytes) of one strategy's solve from its own declaration, with the options it takes
    (:func:`_priced`: the ones it would refuse are left out, and validation then refuses them); an
    unknown strategy costs the base class's conservative default (validation refuses it too)."""
    cls = STRATEGIES.get(DEFAULT_STRATEGY if name is None else name) if isinstance(name, (str, type(None))) else None
    if cls is None:
        c = Strategy.cost(Strategy.__new__(Strategy), rows, muscles)  # the base's default reads no option
        return float(c.cpu_s), int(c.peak_bytes)
    strategy = _priced(cls, options if isinstance(options, dict) else {})
    try:
        c = strategy.cost(rows, muscles)
    except (AllocatorError, TypeError, ValueError):
        c = cls().cost(rows, muscles)
    return float(c.cpu_s), int(c.peak_bytes)


def _priced(cls: type[Strategy], options: dict[str, Any]) -> Strategy:
    """The strategy to price: with ``options`` when it takes them, else with those of them it takes
    one by one (an unknown or invalid option must not hide a costly valid one, such as a method: the
    request is then refused for its cost before validation names the bad option), else its defaults."""
    try:
        return cls(**options)
    except (AllocatorError, TypeError, ValueError):
        pass
    specs = {spec.name: spec for spec in cls.options_spec}
    kept = {}
    for k, v in options.items():
        if k in specs:
            try:
                specs[k].check(f"options.{k}", v)
            except (AllocatorError, TypeError, ValueError):
                continue
            kept[k] = v
    try:
        return cls(**kept)
    except (AllocatorError, TypeError, ValueError):
        return cls()


def estimate(kind: str, body: Any, *, batch_limit: int, budget_s: float, memory_budget_bytes: int | None = None,
             limit_name: str = "COST_BUDGET_S per request",
             memory_limit_name: str = "MEMORY_BUDGET_BYTES per request") -> Estimate:
    """The cost of a parsed request body of route ``kind`` (allocate, batch, compare, hold, sequence,
    recording; a recording's rows are its samples, ``times_s``); raises
    :class:`~service.errors.BatchTooLarge` over BATCH_LIMIT rows and :class:`OverBudget` over
    ``budget_s`` or ``memory_budget_bytes``. A body of the wrong shape costs the minimum: validation
    will say what is wrong."""
    if not isinstance(body, dict):
        return Estimate(*strategy_cost(None, None, 1, BUNDLED_MUSCLES), 1, BUNDLED_MUSCLES)
    m = _muscles(body)
    if kind in ("batch", "compare", "sequence", "recording"):
        field = "times_s" if kind == "recording" else "torques"
        rows = max(1, _len(body.get(field)))
        if rows > batch_limit:
            raise BatchTooLarge(
                field, f"has {rows} rows; this server accepts at most {batch_limit} per request (BATCH_LIMIT)",
                kind="batch_too_large",
            )
    else:
        rows = 1
    if kind == "compare":
        entries = body.get("strategies")
        if not isinstance(entries, list) or not entries:
            entries = [{"strategy": s} for s in STRATEGIES]
        entries = [e if isinstance(e, dict) else {} for e in entries]
        # One batch per entry, one after the other: times add; each entry's peak is freed before the
        # next, but the answers are kept (counted in service_bytes).
        costs = [strategy_cost(e.get("strategy"), e.get("options"), rows, m) for e in entries]
        solve_s = sum(c[0] for c in costs)
        solve_b = max(c[1] for c in costs)
        n_entries = len(entries)
    else:
        solve_s, solve_b = _solve_cost(kind, body, body, rows, m)
        n_entries = 1
    seconds = solve_s + rows * SERVICE_ROW_S * n_entries + (HOLD_EXTRA_S if kind == "hold" else 0.0)
    peak = solve_b + service_bytes(kind, rows, m, n_entries)
    what = f"{rows} row{'s' if rows != 1 else ''}" + (f" on a {m}-muscle model" if m != BUNDLED_MUSCLES else "")
    if seconds > budget_s:
        raise OverBudget(
            "body",
            f"the request is estimated at {seconds:.3g} CPU s ({what}); this server accepts at most {budget_s:g} s "
            f"({limit_name}); {_hint(kind, body, rows, m, lambda r: _seconds(kind, body, r, m) <= budget_s)}",
            kind="over_cost_budget",
        )
    if memory_budget_bytes is not None and peak > memory_budget_bytes:
        raise OverBudget(
            "body",
            f"the request is estimated to need {peak / 2**20:.4g} MiB of memory ({what}); this server accepts at "
            f"most {memory_budget_bytes / 2**20:.4g} MiB ({memory_limit_name}); "
            f"{_hint(kind, body, rows, m, lambda r: _bytes(kind, body, r, m) <= memory_budget_bytes)}",
            kind="over_cost_budget",
        )
    return Estimate(seconds, peak, rows, m)


def _entries(kind: str, body: dict[str, Any]) -> list[dict[str, Any]]:
    if kind != "compare":
        return [body]
    e = body.get("strategies")
    if not isinstance(e, list) or not e:
        return [{"strategy": s} for s in STRATEGIES]
    return [x if isinstance(x, dict) else {} for x in e]


def _solve_cost(kind: str, body: dict[str, Any], entry: dict[str, Any], rows: int, m: int) -> tuple[float, int]:
    """(CPU s, peak bytes) of one entry's solve: the strategy's declaration, through the temporal
    allocation's own (:func:`allocator.temporal.sequence_cost`) for a sequence, through the recording
    pipeline's (:func:`allocator.recording.recording_cost`) for a recording."""
    c = strategy_cost(entry.get("strategy"), entry.get("options"), rows, m)
    if kind == "sequence":
        return sequence_cost(*c, rows, m, body.get("horizon"))
    if kind == "recording":
        name = entry.get("strategy")
        return recording_cost(*c, rows, m, name if isinstance(name, str) else DEFAULT_STRATEGY,
                              body.get("physiology", True), body.get("temporal"))
    return c


def _seconds(kind: str, body: dict[str, Any], rows: int, m: int) -> float:
    es = _entries(kind, body)
    return (sum(_solve_cost(kind, body, e, rows, m)[0] for e in es)
            + rows * SERVICE_ROW_S * len(es) + (HOLD_EXTRA_S if kind == "hold" else 0.0))


def _bytes(kind: str, body: dict[str, Any], rows: int, m: int) -> int:
    es = _entries(kind, body)
    return (max(_solve_cost(kind, body, e, rows, m)[1] for e in es)
            + service_bytes(kind, rows, m, len(es)))


def _hint(kind: str, body: dict[str, Any], rows: int, m: int, fits: Any) -> str:
    """How many rows would fit (bisection over the declarations: they grow with rows), or what else to do."""
    lo, hi = 0, rows
    if kind in ("batch", "compare", "sequence", "recording") and rows > 1:
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if fits(mid):
                lo = mid
            else:
                hi = mid - 1
    if lo >= 1:
        return f"send at most {lo} rows per request with these options"
    return "use another method, criterion or strategy, or a model with fewer muscles"
