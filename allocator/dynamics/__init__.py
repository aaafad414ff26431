"""Dynamics, muscle physiology and gaze holding (Kim, Imran & Yi 2020, sections III–IV).

* :mod:`.physiology` — Hill-type (Thelen 2003) active and passive force–length curves;
* :mod:`.tissue` — passive orbital tissue, elastic and viscous;
* :mod:`.allocation` — allocation with the ``physiology`` switch (length-scaled bounds, passive torque);
* :mod:`.hold` — the tensions that hold a gaze;
* :mod:`.trajectories`, :mod:`.integrator`, :mod:`.simulate` — I θ̈ = T for the globe;
* :mod:`.plots` — the figure of a simulation (``eye-alloc simulate``).

The paper audit (claims, experiments, report) is :mod:`allocator.reproduction`, not here.

Defaults of the loads (physiology = Hill-type muscle curves, tissue = passive orbital tissue) differ on
purpose, and each function states its own:

* :func:`simulate` — both **off**: it is the paper's plant I θ̈ = T (sections III–IV), which the
  reproduction and ``eye-alloc simulate`` replay; the loads change the answer by orders of magnitude
  (the viscous tissue dominates), so a user opts in with ``physiology=True``/``tissue=True``;
* :func:`hold` — both **on**: with neither, nothing loads a still eye, the hold torque is zero and
  every strategy returns F = 0, so the only meaningful hold is a loaded one;
* :func:`allocate_with_physiology` — physiology **on** (turning it on is the function's purpose; off
  it is :func:`allocator.allocate`); it has no tissue switch, because a static allocation's tissue
  torque is the hold torque, which is :func:`hold`'s job.

When on, all three use the same parameters: :class:`HillParameters` () (Thelen 2003) and the UPAT
tissue coefficients (:class:`TissueParameters`).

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
