"""Gaze holding: the muscle forces that keep the globe still at a gaze.

At rest (ω = 0, ω̇ = 0) the torques on the globe balance:

    G F_active + T_pm + T_tissue = 0,   T_tissue = −k φ          (N·mm, head frame)

φ is the rotation vector (rad) of the gaze's orientation from primary position — for Fick angles the
Listing's-law orientation of :func:`allocator.geometry.gaze_rotations` — k the tissue stiffness (:mod:`.tissue`)
and T_pm the passive muscle tensions' torque (:mod:`.physiology`). The muscles must therefore produce
the net torque ``k φ`` (the hold torque); with physiology on, the strategy allocates the active part
``k φ − T_pm`` under length-scaled upper bounds. With tissue and physiology both off nothing loads the
globe and the hold torque is zero.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._api import resolve_model
from .._gaze import gaze_rotations, normalise_gaze
from .._model import EyeModel
from .allocation import LoadedAllocation, allocate_at
from .physiology import parse_physiology
from .tissue import elastic_torque, parse_tissue

__all__ = ["hold", "hold_torque"]


def hold_torque(model: EyeModel, rotation: np.ndarray, tissue: Any = True) -> tuple[np.ndarray, np.ndarray]:
    """(net hold torque, tissue torque), both (3,) N·mm, at a rotation matrix (3, 3): ``(kφ, −kφ)``."""
    params = parse_tissue(tissue, model.globe_radius_mm)
    if params is None:
        return np.zeros(3), np.zeros(3)
    t_tissue = elastic_torque(params, np.asarray(rotation, dtype=float)[None])[0]
    return -t_tissue, t_tissue


def hold(
    gaze: Any,
    *,
    strategy: str = "nonnegative_qp",
    model: EyeModel | str | None = None,
    eye: str | None = None,
    physiology: Any = True,
    tissue: Any = True,
    **options: Any,
) -> LoadedAllocation:
    """Tensions that hold ``gaze`` against passive tissue and passive muscle forces.

    ``gaze``: any single gaze form of :func:`allocator.allocate` (``{"horizontal_deg", "vertical_deg"}``
    Fick angles with Listing's-law torsion, ``{"rotation_vector_deg"}``, ``{"matrix"}``, or ``None``).
    ``physiology``: ``True`` (Thelen 2003 defaults), ``False``, or a mapping (see
    :func:`.physiology.parse_physiology`); ``tissue``: ``True`` (UPAT coefficients), ``False``, a preset
    name or a mapping (see :func:`.tissue.parse_tissue`). ``options`` go to the strategy. The result's
    ``torque`` is the net hold torque (N·mm), ``tissue_torque`` what it balances, ``status`` and
    ``residual`` say whether the muscles can hold the gaze.
    """
    m = resolve_model(model, eye)
    params = parse_physiology(physiology)
    tparams = parse_tissue(tissue, m.globe_radius_mm)
    rot, _ = gaze_rotations(gaze, m.eye)
    net, t_tissue = hold_torque(m, rot[0], tparams if tparams is not None else False)
    return allocate_at(m, rot[0], net, strategy=strategy, options=options, physiology=params,
                       tissue_torque=t_tissue, tissue=tparams, gaze=normalise_gaze(gaze))
