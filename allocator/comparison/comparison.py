"""The result of a comparison: per-request rows, per-strategy summary, attainability and provenance."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._model import EyeModel
from .requests import RequestSet
from .specs import StrategySpec
from .table import row_schema, summary_markdown

__all__ = ["Comparison"]


@dataclass(frozen=True, eq=False)
class Comparison:
    """Strategies compared on one :class:`RequestSet`.

    ``rows``: per-request columns (see :func:`allocator.comparison.table.row_schema` for names and units),
    ``len(strategies) × len(requests)`` rows, strategy-major (row ``k·N + i`` is request ``i`` under
    strategy ``k``). ``summary``: one row per strategy (:data:`~allocator.comparison.table.SUMMARY_SCHEMA`).
    ``margin`` (N,) N·mm and ``attainable`` (N,) bool describe each request against the attainable set
    with force bounds ``lower``/``upper`` (n,) N. ``timings`` (s, µs) and ``execution`` (in-process or
    Dask, partitions) are provenance for the manifest; only timing columns differ between repeated runs.
    """

    requests: RequestSet
    strategies: tuple[StrategySpec, ...]
    model: EyeModel
    rows: dict[str, np.ndarray]
    summary: dict[str, np.ndarray]
    margin: np.ndarray
    attainable: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    timings: dict[str, Any] = field(default_factory=dict)
    execution: dict[str, Any] = field(default_factory=dict)

    @property
    def muscles(self) -> tuple[str, ...]:
        return self.model.muscles

    @property
    def labels(self) -> list[str]:
        """Strategy labels in comparison order."""
        return [s.label for s in self.strategies]

    def __len__(self) -> int:
        return int(len(self.rows["request"]))

    def __str__(self) -> str:
        """A short summary with units: the title and one row per strategy (:meth:`summary_markdown`)."""
        return self.summary_markdown().strip()

    def __repr__(self) -> str:
        return (f"Comparison(requests={len(self.requests)}, strategies={self.labels!r}, model={self.model.name!r}, "
                f"eye={self.model.eye!r}, outside_attainable={int((~self.attainable).sum())})")

    def rows_for(self, strategy: str) -> dict[str, np.ndarray]:
        """The N per-request rows of one strategy label."""
        if strategy not in self.labels:
            from .._errors import OptionError

            raise OptionError("strategy", f"not part of this comparison: {strategy!r}", choices=self.labels)
        sel = self.rows["strategy"] == strategy
        return {k: v[sel] for k, v in self.rows.items()}

    def tensions(self, strategy: str) -> np.ndarray:
        """(N, n) tensions λF (N) of one strategy, muscle axis in :attr:`muscles` order."""
        r = self.rows_for(strategy)
        return np.column_stack([r[f"tension_{m}"] for m in self.muscles])

    def row_schema(self) -> tuple[tuple[str, str, str], ...]:
        return row_schema(self.muscles)

    def to_arrow(self):
        """Per-request rows as a :class:`pyarrow.Table` (units in each field's metadata)."""
        return _arrow(self.rows, self.row_schema())

    def title(self) -> str:
        n_out = int((~self.attainable).sum())
        return (f"{len(self.requests)} requests · model {self.model.name} ({self.model.eye} eye) · "
                f"{n_out} outside the attainable set")

    def summary_markdown(self) -> str:
        """The summary as a Markdown table (what ``summary.md`` holds)."""
        return summary_markdown(self.summary, title=self.title())


def _arrow(columns: dict[str, np.ndarray], schema: tuple[tuple[str, str, str], ...]):
    import pyarrow as pa

    fields, arrays = [], []
    for name, unit, doc in schema:
        arr = pa.array(columns[name].tolist() if columns[name].dtype.kind in "US" else columns[name])
        fields.append(pa.field(name, arr.type, metadata={"unit": unit, "description": doc}))
        arrays.append(arr)
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields))
