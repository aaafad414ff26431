"""The torque the muscles must produce along a recording, by component (N·mm, head frame).

For the globe (a sphere: Iω × ω = 0, no gyroscopic term) with orbital tissue (:mod:`allocator.dynamics.tissue`)
and, with physiology on, passive muscle tensions (:mod:`allocator.dynamics.physiology`):

    I α = T_muscles + T_tissue,   T_tissue = −k φ − c ω
    T_net = T_inertial − T_viscous − T_elastic,   T_inertial = 10⁻³ I α   (I kg·mm², α rad/s²)
    T_active = T_net − T_passive_muscle          (what the strategy allocates)

(the sign convention and the terms of :func:`allocator.dynamics.simulate` and :func:`allocator.hold`: at a
fixation, ω = α = 0, T_net = kφ is ``hold``'s holding torque).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._model import EyeModel
from ..dynamics.physiology import HillParameters, muscle_state, rest_lengths
from ..dynamics.tissue import TissueParameters, elastic_torque, viscous_torque
from ..dynamics.units import inertial_torque_n_mm

__all__ = ["Loads", "loads"]


@dataclass(frozen=True, eq=False)
class Loads:
    """(N, 3) N·mm each: ``inertial`` Iα, ``tissue_viscous`` −cω, ``tissue_elastic`` −kφ,
    ``passive_muscle`` T_pm, ``net`` (what active + passive muscle forces produce), ``active`` (net −
    passive: the strategy's request); ``passive_tensions`` (N, n) N; ``state`` the physiology's
    :class:`~allocator.dynamics.physiology.MuscleState` (None with physiology off)."""

    inertial: np.ndarray
    tissue_viscous: np.ndarray
    tissue_elastic: np.ndarray
    passive_muscle: np.ndarray
    net: np.ndarray
    active: np.ndarray
    passive_tensions: np.ndarray
    state: Any


def loads(model: EyeModel, R: np.ndarray, omega: np.ndarray, alpha: np.ndarray, tissue: TissueParameters | None,
          physiology: HillParameters | None) -> Loads:
    """Torque components at orientations R (N, 3, 3), ω (N, 3) rad/s, α (N, 3) rad/s²."""
    N = R.shape[0]
    inertial = inertial_torque_n_mm(model.inertia_kg_mm2, alpha)
    if tissue is not None:
        visc = viscous_torque(tissue, omega)
        el = elastic_torque(tissue, R)
    else:
        visc = np.zeros((N, 3))
        el = np.zeros((N, 3))
    net = inertial - visc - el
    state = None
    pm = np.zeros((N, 3))
    pt = np.zeros((N, model.n_muscles))
    if physiology is not None:
        state = muscle_state(model, R, physiology, rest_lengths(model))
        if physiology.passive:
            pm = state.passive_torque
            pt = state.passive_tension
    return Loads(inertial, visc, el, pm, net, net - pm, pt, state)
