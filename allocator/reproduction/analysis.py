"""Static analyses behind the reproduction report, all at one orientation (default: primary position).

* :func:`muscle_roles` — each muscle's effects (Tables 1 and 3): the components of its column of G
  named anatomically and ranked by magnitude;
* :func:`table4_group` — a Table 4 group through ``pseudo_inverse`` with the augmentation (Eq. 9);
* :func:`exhaustive_groups` — every 2- and 3-muscle group, solved by nonnegative least squares
  (``scipy.optimize.nnls``) for the motion's unit torque: a group *produces* the motion when its residual
  is zero (to ``tol`` N·mm) with nonnegative forces; for the others the angle between the best
  nonnegative torque and the motion axis says how close they come;
* :func:`minimal_sets` — ``min_activation`` with ``all_sets``.

Torques N·mm, forces N (LR-equivalent, the paper's F), head frame of a right eye unless the model is a
left eye (axes from :func:`.trajectories.motion_axis`).
"""

from __future__ import annotations

from itertools import combinations
from typing import Any

import numpy as np

from .._api import allocate
from .._groups import group_off_muscles
from .._model import EyeModel
from ..dynamics.trajectories import MOTIONS, motion_axis

__all__ = ["EFFECTS", "muscle_roles", "table4_group", "exhaustive_groups", "minimal_sets", "group_torque_angle"]

#: Anatomical names of (+, −) rotations about head x, y, z for a right eye.
EFFECTS = (("Elevation", "Depression"), ("Extorsion", "Intorsion"), ("Adduction", "Abduction"))


def _effect(axis: int, value: float, eye: str) -> str:
    sign = value if (axis == 0 or eye == "right") else -value
    return EFFECTS[axis][0 if sign > 0 else 1]


def muscle_roles(model: EyeModel, rotation: np.ndarray | None = None) -> dict[str, dict[str, Any]]:
    """Per muscle: column (3,) mm (λ-scaled moment of a 1 N activation force), effects ranked by |component|
    with their share of the column norm."""
    R = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
    G = model.moment_matrix_at(R[None])[0]
    out = {}
    for i, name in enumerate(model.muscles):
        g = G[:, i]
        order = np.argsort(-np.abs(g))
        out[name] = {
            "column_mm": g.tolist(),
            "effects": [_effect(int(a), float(g[a]), model.eye) for a in order],
            "shares": (np.abs(g[order]) / np.linalg.norm(g)).tolist(),
        }
    return out


def table4_group(model: EyeModel, motion: str, torque_n_mm: float = 1.0) -> dict[str, Any]:
    """The paper's Eq. 9 with the Table 4 group of ``motion`` for a torque of ``torque_n_mm`` along its axis."""
    d = motion_axis(motion, model.eye)
    r = allocate(torque_n_mm * d, strategy="pseudo_inverse", model=model, group=motion)
    off = group_off_muscles(motion)
    on = tuple(m for m in model.muscles if m not in off)
    return {
        "motion": motion,
        "axis": d.tolist(),
        "torque_n_mm": (torque_n_mm * d).tolist(),
        "muscles_on": list(on),
        "muscles_off": list(off),
        "forces": r.forces_by_muscle,
        "tensions": r.tensions_by_muscle,
        "status": r.status,
        "negative": list(r.negative),
        "residual_norm_n_mm": r.residual_norm,
        "produces": r.status == "optimal",
    }


def group_torque_angle(G: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, float, float]:
    """NNLS of ``G x ≈ d``: (x ≥ 0, residual norm, angle in degrees between G x and d; 180 if G x = 0)."""
    from scipy.optimize import nnls  # here: scipy.optimize costs 0.2 s at import

    x, res = nnls(G, d)
    p = G @ x
    pn = np.linalg.norm(p)
    ang = 180.0 if pn == 0 else float(np.degrees(np.arccos(np.clip(p @ d / (pn * np.linalg.norm(d)), -1.0, 1.0))))
    return x, float(res), ang


def exhaustive_groups(model: EyeModel, motion: str, sizes: tuple[int, ...] = (2, 3), tol: float = 1e-9,
                      rotation: np.ndarray | None = None) -> dict[str, Any]:
    """Every group of the given sizes for the unit torque of ``motion``: which produce it exactly with
    nonnegative forces, and, per size, the closest group (smallest angle) with its forces."""
    R = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
    G = model.moment_matrix_at(R[None])[0]
    d = motion_axis(motion, model.eye)
    producing: dict[int, list[dict[str, Any]]] = {k: [] for k in sizes}
    closest: dict[int, dict[str, Any]] = {}
    for k in sizes:
        for S in combinations(range(model.n_muscles), k):
            x, res, ang = group_torque_angle(G[:, list(S)], d)
            names = tuple(model.muscles[i] for i in S)
            row = {"muscles": list(names), "forces": dict(zip(names, x.tolist())), "residual_n_mm": res, "angle_deg": ang}
            if res <= tol * (1.0 + np.linalg.norm(d)) and np.all(x > tol):
                producing[k].append(row)
            if k not in closest or ang < closest[k]["angle_deg"]:
                closest[k] = row
    return {
        "motion": motion,
        "producing": {str(k): v for k, v in producing.items()},
        "closest": {str(k): v for k, v in closest.items()},
        "n_groups": {str(k): int(sum(1 for _ in combinations(range(model.n_muscles), k))) for k in sizes},
    }


def minimal_sets(model: EyeModel, motion: str, torque_n_mm: float = 1.0) -> dict[str, Any]:
    """``min_activation`` (exact enumeration) for the unit torque of ``motion``."""
    d = motion_axis(motion, model.eye)
    r = allocate(torque_n_mm * d, strategy="min_activation", model=model, all_sets=True)
    sets = [list(s) for s in (r.minimal_sets or [])]
    return {
        "motion": motion,
        "status": r.status,
        "size": len(r.active),
        "chosen": list(r.active),
        "forces": r.forces_by_muscle,
        "all_minimal_sets": sets,
    }


def all_motions(model: EyeModel) -> dict[str, dict[str, Any]]:
    """Table 4 group, exhaustive groups and minimal sets for every primitive motion."""
    return {
        mo: {"table4": table4_group(model, mo), "exhaustive": exhaustive_groups(model, mo), "min_activation": minimal_sets(model, mo)}
        for mo in MOTIONS
    }
