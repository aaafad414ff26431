"""Batch comparison of allocation strategies (N·mm, N; head frame of docs/model-and-frame.md).

* :func:`compare` — requests × strategies → :class:`Comparison` (per-request rows, per-strategy summary);
  one :func:`allocator.allocate_batch` call per strategy, or per strategy and partition on Dask.
* :func:`attainable_set` / :func:`attainable_margins` — the zonotope {G F : l ≤ F ≤ u} at a gaze:
  vertices, faces, volume, membership and signed margin.
* :func:`gaze_field` — a field of gaze: the allocation (tensions, total force, active count, attainability
  margin, status) at every gaze of a horizontal × vertical grid, for the hold torque or a given torque;
  :func:`write_gaze_field` writes its heat maps, Parquet/CSV and manifest (``eye-alloc map``).
* Request suites (:func:`suite_requests`: ``primitives``, ``random``, ``gaze-grid``) and request files
  (:func:`read_requests`: CSV, JSON Lines, Parquet); :func:`write_comparison` writes the run directory.
"""

from .attainable import ATTAINABLE_TOLERANCE, AttainableSet, attainable_margins, attainable_set, force_bounds
from .comparison import Comparison
from .gaze_field import GazeField, gaze_field
from .gaze_field_output import plot_gaze_field, write_gaze_field
from .io import INPUT_FORMATS, RequestFileError, read_requests, write_comparison
from .requests import GAZE_COLUMNS, LABEL_COLUMN, REQUEST_COLUMNS, RequestSet, as_request_set
from .runner import compare
from .specs import StrategySpec, default_strategies, format_strategy_spec, parse_strategies
from .suites import SUITES, gaze_grid_requests, primitive_requests, random_requests, suite_requests

__all__ = [
    "ATTAINABLE_TOLERANCE",
    "AttainableSet",
    "Comparison",
    "GAZE_COLUMNS",
    "GazeField",
    "INPUT_FORMATS",
    "LABEL_COLUMN",
    "REQUEST_COLUMNS",
    "RequestFileError",
    "RequestSet",
    "SUITES",
    "StrategySpec",
    "as_request_set",
    "attainable_margins",
    "attainable_set",
    "compare",
    "default_strategies",
    "force_bounds",
    "format_strategy_spec",
    "gaze_field",
    "gaze_grid_requests",
    "parse_strategies",
    "plot_gaze_field",
    "primitive_requests",
    "random_requests",
    "read_requests",
    "suite_requests",
    "write_comparison",
    "write_gaze_field",
]
