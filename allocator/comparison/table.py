"""Per-request rows and per-strategy summary of a comparison, as ordered numpy columns.

Per-request columns (one row per request and strategy, strategy-major) are listed in :func:`row_schema`
with their units; the summary columns in :data:`SUMMARY_SCHEMA`. Definitions follow
``allocator/_result.py``: tension λᵢFᵢ (N), residual = requested − produced torque (N·mm), internal load
‖(I − G⁺G) F‖ (N), co-contraction (N·mm); effort is Σ Fᵢ² (N², unweighted, LR-equivalent forces).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._result import BatchResult

__all__ = ["batch_columns", "row_schema", "SUMMARY_SCHEMA", "summarise", "summary_markdown", "summary_cells",
           "SUMMARY_HEADERS", "SUMMARY_NOTE", "TIMING_COLUMNS", "RESIDUAL_TOLERANCE"]

#: A row "has a residual" when ‖residual‖ > 1e-9 · (1 + ‖T‖) N·mm (the core's torque tolerance).
RESIDUAL_TOLERANCE = 1e-9
#: Columns that hold wall-clock measurements (differ between runs; everything else is reproducible).
TIMING_COLUMNS = ("solve_time_us", "us_per_request_p50", "us_per_request_p99", "total_time_s")

_REQUEST_SCHEMA: tuple[tuple[str, str, str], ...] = (
    ("request", "", "0-based position of the request in the input"),
    ("label", "", "request name (primitive motion, inside/outside, gaze) or empty"),
    ("torque_x", "N·mm", "requested torque, head frame x (+ elevation)"),
    ("torque_y", "N·mm", "requested torque, head frame y (+ extorsion, right eye)"),
    ("torque_z", "N·mm", "requested torque, head frame z (+ adduction, right eye)"),
    ("gaze_horizontal_deg", "deg", "Fick horizontal gaze (+ adduction); 0 = primary position"),
    ("gaze_vertical_deg", "deg", "Fick vertical gaze (+ elevation); torsion by Listing's law"),
    ("attainable", "", "torque inside the attainable set (force bounds of the comparison) at its gaze"),
    ("attainable_margin", "N·mm", "signed distance to the attainable set's boundary: + inside, − outside"),
    ("strategy", "", "strategy spec as given (name and options)"),
    ("strategy_name", "", "strategy name"),
    ("strategy_options", "", "strategy options as JSON"),
    ("status", "", "optimal | unattainable | negative_tension | above_maximum | solver_error"),
)
_RESULT_SCHEMA: tuple[tuple[str, str, str], ...] = (
    ("residual_x", "N·mm", "requested − produced torque, x"),
    ("residual_y", "N·mm", "requested − produced torque, y"),
    ("residual_z", "N·mm", "requested − produced torque, z"),
    ("residual_norm", "N·mm", "Euclidean norm of the residual torque"),
    ("active_count", "", "muscles with F > tolerance"),
    ("negative_count", "", "muscles with F < −tolerance (pushing; reported, never clipped)"),
    ("effort", "N²", "Σ Fᵢ² (LR-equivalent forces, unweighted)"),
    ("max_tension", "N", "largest tension λᵢFᵢ"),
    ("internal_load", "N", "‖(I − G⁺G) F‖, the torque-free part of F"),
    ("co_contraction", "N·mm", "Σ |Fᵢ| ‖gᵢ‖ − ‖G F‖, torque spent by muscles against each other"),
    ("backend", "", "solver that answered the row"),
    ("solve_time_us", "µs", "wall time of the allocate_batch call that produced the row ÷ its rows (median over repeats)"),
)

SUMMARY_SCHEMA: tuple[tuple[str, str, str], ...] = (
    ("strategy", "", "strategy spec as given"),
    ("strategy_name", "", "strategy name"),
    ("strategy_options", "", "strategy options as JSON"),
    ("requests", "", "number of requests"),
    ("residual_mean", "N·mm", "mean residual norm"),
    ("residual_max", "N·mm", "largest residual norm"),
    ("frac_residual", "", "fraction of requests left with a residual (> 1e-9·(1 + ‖T‖) N·mm)"),
    ("frac_unattainable", "", "fraction with status unattainable"),
    ("frac_negative", "", "fraction with a negative tension"),
    ("frac_optimal", "", "fraction with status optimal"),
    ("effort_mean", "N²", "mean Σ Fᵢ²"),
    ("max_tension", "N", "largest tension λᵢFᵢ over all requests"),
    ("active_mean", "", "mean number of active muscles"),
    ("internal_load_mean", "N", "mean internal load"),
    ("co_contraction_mean", "N·mm", "mean co-contraction"),
    ("reference_rows", "", "rows the fast engine handed to the reference solver"),
    ("us_per_request_p50", "µs", "median over timed allocate_batch calls of wall time ÷ rows"),
    ("us_per_request_p99", "µs", "99th percentile of the same"),
    ("total_time_s", "s", "wall time of all this strategy's calls (first repeat)"),
)


def row_schema(muscles: tuple[str, ...]) -> tuple[tuple[str, str, str], ...]:
    """(column, unit, description) of every per-request column, tension columns in muscle order."""
    tensions = tuple((f"tension_{m}", "N", f"tension λF of {m}") for m in muscles)
    return _REQUEST_SCHEMA + tensions + _RESULT_SCHEMA


def batch_columns(batch: BatchResult) -> dict[str, np.ndarray]:
    """The result columns of one :class:`BatchResult` (plain arrays; cheap to send between processes)."""
    return {
        "status": np.asarray(batch.status, dtype=str),
        "tensions": np.asarray(batch.tensions, dtype=float),
        "residual": np.asarray(batch.residual, dtype=float),
        "residual_norm": np.asarray(batch.residual_norm, dtype=float),
        "active_count": batch.active.sum(axis=1).astype(np.int64),
        "negative_count": batch.negative.sum(axis=1).astype(np.int64),
        "effort": np.einsum("Nk,Nk->N", batch.forces, batch.forces),
        "max_tension": batch.tensions.max(axis=1),
        "internal_load": np.asarray(batch.internal_load, dtype=float),
        "co_contraction": np.asarray(batch.co_contraction, dtype=float),
        "backend": np.asarray(batch.backend, dtype=str),
    }


def _frac(mask: np.ndarray) -> float:
    return float(np.mean(mask)) if mask.size else 0.0


def summarise(rows: dict[str, np.ndarray], labels: list[str], timings: dict[str, dict[str, Any]]) -> dict[str, np.ndarray]:
    """One summary row per strategy label (in ``labels`` order) from the per-request columns."""
    out: dict[str, list[Any]] = {name: [] for name, _, _ in SUMMARY_SCHEMA}
    strat = rows["strategy"]
    T = np.column_stack([rows["torque_x"], rows["torque_y"], rows["torque_z"]])
    tol = RESIDUAL_TOLERANCE * (1.0 + np.linalg.norm(T, axis=1))
    for lab in labels:
        sel = strat == lab
        first = int(np.flatnonzero(sel)[0])
        status = rows["status"][sel]
        per_req = np.asarray(timings[lab]["us_per_request_samples"], dtype=float)
        vals = {
            "strategy": lab,
            "strategy_name": str(rows["strategy_name"][first]),
            "strategy_options": str(rows["strategy_options"][first]),
            "requests": int(sel.sum()),
            "residual_mean": float(rows["residual_norm"][sel].mean()),
            "residual_max": float(rows["residual_norm"][sel].max()),
            "frac_residual": _frac(rows["residual_norm"][sel] > tol[sel]),
            "frac_unattainable": _frac(status == "unattainable"),
            "frac_negative": _frac(rows["negative_count"][sel] > 0),
            "frac_optimal": _frac(status == "optimal"),
            "effort_mean": float(rows["effort"][sel].mean()),
            "max_tension": float(rows["max_tension"][sel].max()),
            "active_mean": float(rows["active_count"][sel].mean()),
            "internal_load_mean": float(rows["internal_load"][sel].mean()),
            "co_contraction_mean": float(rows["co_contraction"][sel].mean()),
            "reference_rows": int(timings[lab]["reference_rows"]),
            "us_per_request_p50": float(np.percentile(per_req, 50)),
            "us_per_request_p99": float(np.percentile(per_req, 99)),
            "total_time_s": float(timings[lab]["total_time_s"]),
        }
        for k, v in vals.items():
            out[k].append(v)
    return {k: np.asarray(v) for k, v in out.items()}


def _g(x: float, digits: int = 3) -> str:
    if x == 0:
        return "0"
    return f"{x:.{digits}g}"


SUMMARY_HEADERS = ("strategy", "resid. mean", "resid. max", "w/ resid.", "unattain.", "neg. F", "effort", "max λF",
                   "active", "internal", "µs p50", "µs p99")
SUMMARY_NOTE = ("Residual torque norm in N·mm (mean, max; w/ resid.: share above 1e-9·(1 + ‖T‖)); unattain.: status "
                "unattainable; neg. F: share with a negative (pushing) force; effort: mean ΣF², N²; max λF: largest "
                "tension, N; active: mean active muscles; internal: mean internal load ‖(I − G⁺G)F‖, N; µs per "
                "request of the allocate_batch calls (p50/p99 over calls).")


def summary_cells(summary: dict[str, np.ndarray]) -> list[list[str]]:
    """The summary formatted for display, one list of cells (:data:`SUMMARY_HEADERS`) per strategy."""
    pct = lambda v: f"{100 * v:.3g} %"  # noqa: E731
    rows = []
    for i in range(len(summary["strategy"])):
        rows.append([
            str(summary["strategy"][i]),
            _g(summary["residual_mean"][i], 2),
            _g(summary["residual_max"][i], 2),
            pct(summary["frac_residual"][i]),
            pct(summary["frac_unattainable"][i]),
            pct(summary["frac_negative"][i]),
            _g(summary["effort_mean"][i]),
            _g(summary["max_tension"][i]),
            f"{summary['active_mean'][i]:.2f}",
            _g(summary["internal_load_mean"][i]),
            f"{summary['us_per_request_p50'][i]:.0f}",
            f"{summary['us_per_request_p99'][i]:.0f}",
        ])
    return rows


def summary_markdown(summary: dict[str, np.ndarray], *, title: str | None = None) -> str:
    """A Markdown table of the summary; units in the paragraph under it."""
    lines = [f"**{title}**", ""] if title else []
    lines += ["| " + " | ".join(SUMMARY_HEADERS) + " |",
              "|" + "|".join(["---"] + ["---:"] * (len(SUMMARY_HEADERS) - 1)) + "|"]
    for cells in summary_cells(summary):
        lines.append("| " + " | ".join([f"`{cells[0]}`"] + cells[1:]) + " |")
    lines += ["", SUMMARY_NOTE]
    return "\n".join(lines) + "\n"
