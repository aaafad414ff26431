"""Eye-muscle force allocation (Kim, Imran & Yi, IEEE Access 2020).

Units: mm, N, N·mm; head-fixed frame of eye-geometry.md (x temporal for the right eye, y anterior,
z superior; +x elevation, +y extorsion, +z adduction for the right eye).
"""

from ._api import allocate, allocate_batch, backends, parse_strategy_spec, resolve_model, strategies
from ._errors import (
    AllocatorError,
    GazeError,
    ModelError,
    OptionError,
    SolverError,
    TorqueError,
    UnknownBackendError,
    UnknownMuscleError,
    UnknownStrategyError,
)
from ._gaze import gaze_rotations, listing_rotation_matrices
from ._limits import GAZE_LIMIT_DEG, GAZE_LIMIT_REASON
from ._groups import GROUPS, group_constraints, group_off_muscles
from ._model import HUMAN_MUSCLES, WRAPS, EyeModel, bundled_models
from ._problem import AllocationProblem, build_problem
from ._result import STATUSES, AllocationResult, BatchResult
from ._certify import kkt_violation
from .comparison import AttainableSet, Comparison, attainable_margins, attainable_set, compare
from .dynamics import (
    HillParameters,
    LoadedAllocation,
    SimulationResult,
    TissueParameters,
    Trajectory,
    acceleration_profile,
    allocate_with_physiology,
    gaze_profile,
    hold,
    primitive_motion,
    simulate,
)
from .dynamics.reproduce import reproduce

__version__ = "0.1.0"

__all__ = [
    "HillParameters",
    "LoadedAllocation",
    "SimulationResult",
    "TissueParameters",
    "Trajectory",
    "acceleration_profile",
    "allocate_with_physiology",
    "gaze_profile",
    "hold",
    "primitive_motion",
    "simulate",
    "reproduce",
    "AllocationProblem",
    "AllocationResult",
    "AllocatorError",
    "AttainableSet",
    "BatchResult",
    "Comparison",
    "EyeModel",
    "GAZE_LIMIT_DEG",
    "GAZE_LIMIT_REASON",
    "GROUPS",
    "GazeError",
    "HUMAN_MUSCLES",
    "ModelError",
    "OptionError",
    "STATUSES",
    "SolverError",
    "TorqueError",
    "UnknownBackendError",
    "UnknownMuscleError",
    "UnknownStrategyError",
    "WRAPS",
    "__version__",
    "allocate",
    "allocate_batch",
    "attainable_margins",
    "attainable_set",
    "backends",
    "build_problem",
    "bundled_models",
    "compare",
    "gaze_rotations",
    "group_constraints",
    "group_off_muscles",
    "kkt_violation",
    "listing_rotation_matrices",
    "parse_strategy_spec",
    "resolve_model",
    "strategies",
]
