"""One time step of I ω̇ = T for a uniform sphere, orientation kept on SO(3).

For a sphere the inertia is isotropic (I = ⅖ M R², kg·mm²), so Euler's equations lose the gyroscopic
term and, in the head (space) frame, ``I_c ω̇ = T_held − c ω`` with ``I_c = 10⁻³ I`` (N·mm·s²/rad, see
:mod:`.units`), ``T_held`` (N·mm) the muscle and elastic torques held over the step (zero-order hold)
and ``c`` (N·mm·s/rad) the tissue viscosity. The step

    ω_{k+1} = (ω_k + Δt T_held / I_c) / (1 + c Δt / I_c)          (viscosity implicit, backward Euler)
    R_{k+1} = exp([½(ω_k + ω_{k+1}) Δt]×) R_k                      (rotation-vector update, scipy Rotation)

is unconditionally stable for the stiff tissue damping (I/c ≈ 0.2 ms) and, without viscosity, exact
for ω under a held torque and exact for the orientation whenever ω stays parallel to a fixed axis (the
paper's primitive motions): the angle advances by ω_k Δt + ½ α Δt². The orientation is composed as a
unit quaternion, so it stays a rotation (orthonormal, det +1) to rounding at every step — no Euler
angles and no drift.
"""

from __future__ import annotations

import numpy as np

from .units import N_MM_PER_KG_MM2_S2

__all__ = ["step"]


def step(
    rotation: Rotation,
    omega: np.ndarray,
    torque_held_n_mm: np.ndarray,
    dt_s: float,
    inertia_kg_mm2: float,
    viscous_n_mm_s_per_rad: float = 0.0,
) -> tuple[Rotation, np.ndarray]:
    """Advance (R, ω) by ``dt_s``; returns the new rotation and angular velocity (rad/s, head frame)."""
    i_c = N_MM_PER_KG_MM2_S2 * inertia_kg_mm2
    w0 = np.asarray(omega, dtype=float)
    w1 = (w0 + dt_s * np.asarray(torque_held_n_mm, dtype=float) / i_c) / (1.0 + viscous_n_mm_s_per_rad * dt_s / i_c)
    # Left-multiplication: ω is a head-frame (spatial) angular velocity.
    from scipy.spatial.transform import Rotation  # here: scipy.spatial costs 0.3 s at import

    r1 = Rotation.from_rotvec(0.5 * (w0 + w1) * dt_s) * rotation
    return r1, w1
