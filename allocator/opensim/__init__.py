"""OpenSim interoperability: ``.osim`` eye models in, ``.mot``/``.sto`` storage files in and out.

* :func:`read_osim` (also :meth:`allocator.EyeModel.from_osim`) — an OpenSim 3.x/4.x model's eye;
* :func:`strip_plugins` — a copy of a model file without plugin elements pip's OpenSim cannot load;
* :func:`read_storage` / :func:`read_motion` — an OpenSim storage file, and its eye-joint coordinates as
  globe rotations (head frame) for :func:`allocator.dynamics.simulate`, ``hold`` and ``compare``;
* :func:`write_storage`, :func:`simulation_storage` and :func:`comparison_storages` — results as an
  OpenSim ``.sto`` (activations as ``<muscle>.activation``, forces in N, SI units);
* :func:`motion_requests` — holding torques along a motion, as comparison requests;
* :func:`static_optimization` — OpenSim's own StaticOptimization, set up as the cross-validation needs it.
"""

from ._compare import comparison_storages, fick_from_rotations, motion_requests
from .._joint import EyeJoint
from ._osim import UPAT_MUSCLE_NAMES, OsimPluginWarning, muscle_names_for, read_osim, strip_plugins
from ._static_optimization import static_optimization
from ._storage import Motion, Storage, read_motion, read_storage, simulation_storage, write_storage

__all__ = [
    "static_optimization",
    "EyeJoint",
    "comparison_storages",
    "fick_from_rotations",
    "motion_requests",
    "Motion",
    "OsimPluginWarning",
    "Storage",
    "UPAT_MUSCLE_NAMES",
    "muscle_names_for",
    "read_motion",
    "read_osim",
    "read_storage",
    "simulation_storage",
    "strip_plugins",
    "write_storage",
]

# The joint and the .osim reader live below the model (allocator._joint, allocator._osim: the model
# needs them, and nothing above it); they are OpenSim's interface all the same, and named so (httpx's
# way: an export says the public module it belongs to).
for _name in ("EyeJoint", "OsimPluginWarning", "muscle_names_for", "strip_plugins"):
    globals()[_name].__module__ = __name__
del _name
