"""Unit conversions used by the dynamics, derived once and named.

The library's torque unit is the N·mm; the globe's inertia is in kg·mm² (:attr:`EyeModel.inertia_kg_mm2`).

* 1 N = 1 kg·m/s² = 10³ kg·mm/s², so **1 N·mm = 10³ kg·mm²/s²** and, for I in kg·mm² and α in rad/s²,
  ``T [N·mm] = 1e-3 · I [kg·mm²] · α [rad/s²]``  (:func:`inertial_torque_n_mm`).
* 1 mg = 10⁻⁶ kg, so **1 mg·mm²/s² = 10⁻⁶ kg·mm²/s² = 10⁻⁹ N·mm = 10⁻¹² N·m**. The paper's
  adduction torque 4.8 × 10⁴ mg·mm²/s² is 4.8 × 10⁻² kg·mm²/s² = 4.8 × 10⁻⁵ N·mm = 4.8 × 10⁻⁸ N·m.
* 1 N·m = 10³ N·mm: the UPAT tissue coefficients 2.225 × 10⁻³ N·m/rad and 2 × 10⁻³ N·m·s/rad are
  2.225 N·mm/rad and 2 N·mm·s/rad.
* 1 gf = 9.80665 × 10⁻³ N (standard gravity).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "N_MM_PER_KG_MM2_S2",
    "N_MM_PER_MG_MM2_S2",
    "N_MM_PER_N_M",
    "N_PER_GF",
    "inertial_torque_n_mm",
    "angular_acceleration_rad_s2",
    "n_mm_to_mg_mm2_s2",
    "mg_mm2_s2_to_n_mm",
]

#: 1 kg·mm²/s² expressed in N·mm.
N_MM_PER_KG_MM2_S2 = 1e-3
#: 1 mg·mm²/s² expressed in N·mm.
N_MM_PER_MG_MM2_S2 = 1e-9
#: 1 N·m expressed in N·mm.
N_MM_PER_N_M = 1e3
#: 1 gram-force in N.
N_PER_GF = 9.80665e-3


def inertial_torque_n_mm(inertia_kg_mm2: float, alpha_rad_s2: np.ndarray) -> np.ndarray:
    """``T = I α`` in N·mm for I in kg·mm² and α (…, 3) in rad/s² (head frame)."""
    return N_MM_PER_KG_MM2_S2 * inertia_kg_mm2 * np.asarray(alpha_rad_s2, dtype=float)


def angular_acceleration_rad_s2(inertia_kg_mm2: float, torque_n_mm: np.ndarray) -> np.ndarray:
    """``α = T / I`` in rad/s² for T (…, 3) in N·mm and I in kg·mm²."""
    return np.asarray(torque_n_mm, dtype=float) / (N_MM_PER_KG_MM2_S2 * inertia_kg_mm2)


def n_mm_to_mg_mm2_s2(torque_n_mm: np.ndarray | float) -> np.ndarray | float:
    """N·mm → mg·mm²/s² (the unit of the paper's Fig. 8 torques)."""
    return np.asarray(torque_n_mm, dtype=float) / N_MM_PER_MG_MM2_S2


def mg_mm2_s2_to_n_mm(torque: np.ndarray | float) -> np.ndarray | float:
    """mg·mm²/s² → N·mm."""
    return np.asarray(torque, dtype=float) * N_MM_PER_MG_MM2_S2
