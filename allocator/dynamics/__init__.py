"""Dynamics, muscle physiology and gaze holding (Kim, Imran & Yi 2020, sections III–IV).

* :mod:`.physiology` — Hill-type (Thelen 2003) active and passive force–length curves;
* :mod:`.tissue` — passive orbital tissue, elastic and viscous;
* :mod:`.allocation` — allocation with the ``physiology`` switch (length-scaled bounds, passive torque);
* :mod:`.hold` — the tensions that hold a gaze;
* :mod:`.trajectories`, :mod:`.integrator`, :mod:`.simulate` — I θ̈ = T for the globe;
* :mod:`.plots` — the figure of a simulation (``eye-alloc simulate``).

The paper audit (claims, experiments, report) is :mod:`allocator.reproduction`, not here.

Units: s, rad (deg where named), mm, N, N·mm, kg·mm²; head frame (+x elevation, +y extorsion, +z
adduction for a right eye). See :mod:`.units` for the conversions.
"""

from .allocation import LoadedAllocation, allocate_with_physiology
from .hold import hold, hold_torque
from .physiology import HillParameters, active_force_length, muscle_state, passive_force_length
from .simulate import SimulationResult, simulate
from .tissue import TissueParameters
from .trajectories import (
    MOTIONS,
    Trajectory,
    acceleration_profile,
    gaze_profile,
    load_profile,
    motion_axis,
    primitive_motion,
)

__all__ = [
    "HillParameters",
    "LoadedAllocation",
    "MOTIONS",
    "SimulationResult",
    "TissueParameters",
    "Trajectory",
    "acceleration_profile",
    "active_force_length",
    "allocate_with_physiology",
    "gaze_profile",
    "hold",
    "hold_torque",
    "load_profile",
    "motion_axis",
    "muscle_state",
    "passive_force_length",
    "primitive_motion",
    "simulate",
]
