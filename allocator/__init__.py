"""Eye-muscle force allocation (Kim, Imran & Yi, IEEE Access 2020).

Units: mm, N, N·mm; head-fixed frame of docs/model-and-frame.md (x temporal for the right eye, y anterior,
z superior; +x elevation, +y extorsion, +z adduction for the right eye).

Public API, two tiers (each public module has its own ``__all__``; names starting with ``_`` and
modules starting with ``_`` are private and may change without notice):

* tier 1, here: what a user calls — :func:`allocate`, :func:`allocate_batch`, :func:`strategies`,
  :func:`backends`, :class:`EyeModel`, :func:`bundled_models`, :func:`compare`,
  :func:`attainable_set`, :func:`attainable_margins`, :func:`simulate` (with :func:`primitive_motion`/:func:`gaze_profile`),
  :func:`hold`, :func:`allocate_with_physiology`, :func:`reproduce`, :func:`process_recording` (a tracker
  recording → muscle force histories, with :class:`RecordingResult`), the result types, the
  :data:`STATUSES` and :data:`GROUPS` choices, and the typed errors;
* tier 2, public submodules for building on the library: :mod:`allocator.model` (model constants,
  ``resolve_model``, the model-derived default bound), :mod:`allocator.geometry` (gazes, muscle paths),
  :mod:`allocator.problem` (``build_problem``, strategy specs), :mod:`allocator.certify`
  (``kkt_violation``), :mod:`allocator.groups` (Table 4 groups), :mod:`allocator.solvers` (QP backends),
  :mod:`allocator.formulations` (the strategy registry and base class), :mod:`allocator.comparison`,
  :mod:`allocator.dynamics` (physics), :mod:`allocator.reproduction` (the paper audit),
  :mod:`allocator.recording` (tracker recordings: readers, processing, outputs).
"""

from ._api import allocate, allocate_batch, backends, strategies
from ._errors import (
    AllocatorError,
    GazeError,
    ModelError,
    OptionError,
    RecordingError,
    TorqueError,
    UnknownBackendError,
    UnknownMuscleError,
    UnknownStrategyError,
)
from ._groups import GROUPS
from ._model import EyeModel, bundled_models
from ._result import STATUSES, AllocationResult, BatchResult

#: Names served by the feature packages, imported on first use (PEP 562) so that ``import allocator``
#: costs what allocating needs: each brings many modules (and scipy where it is used).
_LAZY = {
    "comparison": ("AttainableSet", "Comparison", "attainable_margins", "attainable_set", "compare"),
    "dynamics": ("LoadedAllocation", "SimulationResult", "Trajectory", "allocate_with_physiology", "gaze_profile",
                 "hold", "primitive_motion", "simulate"),
    "recording": ("RecordingResult", "process_recording"),
    "reproduction": ("reproduce",),
}
_LAZY_NAMES = {name: package for package, names in _LAZY.items() for name in names}


def __getattr__(name: str):
    package = _LAZY_NAMES.get(name)
    if package is None:
        raise AttributeError(f"module 'allocator' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f".{package}", __name__), name)
    globals()[name] = value  # the next lookup is an ordinary one
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY_NAMES))

__version__ = "0.1.0"

__all__ = [
    # allocation
    "allocate",
    "allocate_batch",
    "strategies",
    "backends",
    "STATUSES",
    "GROUPS",
    "AllocationResult",
    "BatchResult",
    # the eye model
    "EyeModel",
    "bundled_models",
    # comparison of strategies
    "compare",
    "attainable_set",
    "attainable_margins",
    "Comparison",
    "AttainableSet",
    # dynamics: simulation, gaze holding, physiology
    "simulate",
    "hold",
    "allocate_with_physiology",
    "primitive_motion",
    "gaze_profile",
    "Trajectory",
    "SimulationResult",
    "LoadedAllocation",
    # the paper audit
    "reproduce",
    # tracker recordings
    "process_recording",
    "RecordingResult",
    # errors
    "AllocatorError",
    "GazeError",
    "ModelError",
    "OptionError",
    "RecordingError",
    "TorqueError",
    "UnknownBackendError",
    "UnknownMuscleError",
    "UnknownStrategyError",
    "__version__",
]
