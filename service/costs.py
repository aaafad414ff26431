"""Cheap limits and the per-request cost estimate, computed from the parsed JSON *before* validation.

Every check here is O(1) in the body (it reads lengths and a few option values, never the rows), so
a request over a limit is refused before the service spends time proportional to what it sent.

The estimate is CPU seconds on one core::

    cost = FIXED_S + rows × per_row_s(strategy, method, backend) × muscle_factor(strategy, m)

with ``per_row_s`` measured on this project's 2-core reference machine for the bundled six-muscle
models (a batch's per-row time, about twice the median, so the estimate errs high) and
``muscle_factor`` the growth with the muscle count m of an inline model: (m/6)² for the QPs and the
pseudo-inverse, 2^(m−6) for min_activation's exact search (the subsets it may visit). The request is
refused when cost > COST_BUDGET_S; below :data:`INLINE_S` it is solved on the event loop (a thread or
process hop would cost more than the solve), above it in a killable solver process.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .errors import BatchTooLarge, InputError

__all__ = ["Cost", "estimate", "INLINE_S", "FIXED_S", "PER_ROW_S", "OverBudget"]

#: Fixed cost of one request's library call (option resolution, G, diagnostics), s.
FIXED_S = 1.5e-3
#: Estimated cost below which a request is solved on the event loop, s.
INLINE_S = 4e-3
#: Per-row cost by (strategy, method or backend), s, six muscles.
PER_ROW_S: dict[tuple[str, str], float] = {
    ("pseudo_inverse", "*"): 1e-5,
    ("nonnegative_qp", "auto"): 3e-5,
    ("nonnegative_qp", "active_set"): 3e-5,  # the former name of dual_newton
    ("nonnegative_qp", "dual_newton"): 3e-5,
    ("nonnegative_qp", "daqp"): 4e-4,
    ("nonnegative_qp", "quadprog"): 4e-4,
    ("nonnegative_qp", "cvxpy"): 5e-3,
    ("nonnegative_qp", "*"): 3e-3,  # the other qpsolvers backends (osqp, clarabel, ...)
    ("min_activation", "enumerate"): 3e-4,
    ("min_activation", "auto"): 3e-4,
    ("min_activation", "milp"): 7e-2,
    # Batched paths 8–35 µs/row measured (benchmarks/recruitment.py); high exponents send some rows to
    # the per-row reference, so the estimate errs well above the median.
    ("recruitment", "auto"): 2e-4,
    ("recruitment", "active_set"): 2e-4,
    ("recruitment", "cvxpy"): 5e-3,
}
#: /v1/hold: a solve plus the physiology curves and the tissue torque, per request.
HOLD_EXTRA_S = 3e-3
#: /v1/recording: per sample, besides the allocation — filtering, Listing's-law kinematics (nine
#: rotation evaluations), physiology and tissue, the JSON columns; measured ≈ 50 µs/sample under load.
RECORDING_PER_SAMPLE_S = 1e-4
#: /v1/recording samples solved one by one (allocator.recording.allocation): every sample when
#: physiology bounds are on with a strategy other than nonnegative_qp/min_activation, or with a tonic
#: floor; measured 3.5 ms (one-row batches) to 13 ms (allocate_at) per sample.
RECORDING_PER_SAMPLE_RESOLVE_S = 2e-2
#: Muscle count of the bundled models (the reference of PER_ROW_S).
REFERENCE_MUSCLES = 6
#: min_activation's enumeration is used up to this many muscles (allocator.formulations.min_activation).
ENUMERATE_MAX_MUSCLES = 10


class OverBudget(InputError):
    """The request's estimated CPU time is above COST_BUDGET_S (422 ``over_cost_budget``)."""

    error = "over_cost_budget"


@dataclass(frozen=True)
class Cost:
    """An estimate: ``seconds`` of CPU, for ``rows`` rows on an ``muscles``-muscle model."""

    seconds: float
    rows: int
    muscles: int

    @property
    def inline(self) -> bool:
        return self.seconds <= INLINE_S


def _len(v: Any) -> int:
    return len(v) if isinstance(v, (list, dict)) else 0


def _muscles(body: dict[str, Any]) -> int:
    model = body.get("model")
    if isinstance(model, dict):
        return max(1, _len(model.get("muscles")))
    return REFERENCE_MUSCLES


def _per_row(strategy: Any, options: Any, muscles: int) -> float:
    opts = options if isinstance(options, dict) else {}
    strategy = strategy if isinstance(strategy, str) else "nonnegative_qp"
    if strategy == "min_activation":
        method = opts.get("method", "auto")
        if method == "auto":
            method = "enumerate" if muscles <= ENUMERATE_MAX_MUSCLES else "milp"
        base = PER_ROW_S.get((strategy, method if isinstance(method, str) else "auto"), PER_ROW_S[(strategy, "milp")])
        factor = 2.0 ** max(0, muscles - REFERENCE_MUSCLES)
        if opts.get("all_sets") is True:
            factor *= 2.0  # every minimal set, not the first: the whole level is visited
        return base * factor
    key = opts.get("backend", "auto") if strategy in ("nonnegative_qp", "recruitment") else "*"
    base = PER_ROW_S.get((strategy, key if isinstance(key, str) else "*"), PER_ROW_S.get((strategy, "*"), 3e-3))
    return base * max(1.0, (muscles / REFERENCE_MUSCLES) ** 2)


def _resolved_per_sample(body: dict[str, Any]) -> bool:
    """Whether a /v1/recording body makes every sample a solve of its own (see RECORDING_PER_SAMPLE_RESOLVE_S)."""
    phys = body.get("physiology", True)
    if phys is False:
        return False
    tonic = phys.get("tonic_activation", 0) if isinstance(phys, dict) else 0
    active = phys.get("active", True) if isinstance(phys, dict) else True
    strategy = body.get("strategy", "nonnegative_qp")
    return bool(tonic) or (active is not False and strategy not in ("nonnegative_qp", "min_activation"))


def estimate(kind: str, body: Any, *, batch_limit: int, budget_s: float,
             limit_name: str = "COST_BUDGET_S per request") -> Cost:
    """The cost of a parsed request body of route ``kind`` (allocate, batch, compare, hold, recording); raises
    :class:`~service.errors.BatchTooLarge` over BATCH_LIMIT rows and :class:`OverBudget` over
    ``budget_s``. A body of the wrong shape costs the minimum: validation will say what is wrong."""
    if not isinstance(body, dict):
        return Cost(FIXED_S, 1, REFERENCE_MUSCLES)
    m = _muscles(body)
    if kind in ("batch", "compare", "recording"):
        rows = max(1, _len(body.get("times_s" if kind == "recording" else "torques")))
        if rows > batch_limit:
            raise BatchTooLarge(
                "torques", f"has {rows} rows; this server accepts at most {batch_limit} per request (BATCH_LIMIT)",
                kind="batch_too_large",
            )
    else:
        rows = 1
    if kind == "compare":
        entries = body.get("strategies")
        if not isinstance(entries, list) or not entries:
            entries = [{"strategy": s} for s in ("pseudo_inverse", "nonnegative_qp", "min_activation")]
        per_row = sum(_per_row(e.get("strategy"), e.get("options"), m) for e in entries if isinstance(e, dict))
    else:
        per_row = _per_row(body.get("strategy"), body.get("options"), m)
    if kind == "recording":
        per_row += RECORDING_PER_SAMPLE_S + (RECORDING_PER_SAMPLE_RESOLVE_S if _resolved_per_sample(body) else 0.0)
    seconds = FIXED_S + rows * per_row + (HOLD_EXTRA_S if kind == "hold" else 0.0)
    if seconds > budget_s:
        what = f"{rows} row{'s' if rows != 1 else ''}" + (f" on a {m}-muscle model" if m != REFERENCE_MUSCLES else "")
        fit = int(max(0.0, budget_s - FIXED_S) // per_row) if per_row > 0 else rows
        hint = (f"send at most {fit} rows per request with these options" if fit >= 1
                else "use another method or strategy, or fewer muscles")
        raise OverBudget(
            "body",
            f"the request is estimated at {seconds:.3g} CPU s ({what}, {per_row * 1e3:.3g} ms per row); this server "
            f"accepts at most {budget_s:g} s ({limit_name}); {hint}",
            kind="over_cost_budget",
        )
    return Cost(seconds, rows, m)
