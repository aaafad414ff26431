"""The computations the reproduction report rests on (no file writing here).

Settings (:class:`Setting`): the paper's trajectory is constant angular acceleration for 0.1 s about
a primitive axis; the paper does not state the acceleration, so we choose the one that turns the globe
``angle_deg`` (default 10°) in that time and say so. Steps ``dt_s`` (default 1 ms). The paper's own
torque figure (T_z = 4.8 × 10⁴ mg·mm²/s² for Adduction) implies another acceleration,
α_paper = T_z / I; the two-muscle Depression is also run at α_paper so both readings are on record.

Two-muscle Depression (SO + IR), three readings:

* ``two_muscle``: ``pseudo_inverse`` with ``muscles_off = [LR, MR, SR, IO]`` — the core keeps the
  switch-off rows exactly (only SO and IR pull) and fits the torque in least squares over x, y, z;
* ``eq9_printed`` (static only): Eq. 9 exactly as printed, F = B⁺[T; 0] with B = [G; A] (7 × 6); for an
  overdetermined B its least squares *trades* the switch-off rows against the torque rows, so the
  "off" muscles carry small forces (the paper's Fig. 9a calls them negligible);
* ``xy_exact`` (static only): SO and IR solving the x and y rows exactly, all the error left about z —
  the reading of Fig. 10 (y balanced, z not).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .._model import EyeModel
from .analysis import all_motions, muscle_roles, table4_group
from ..dynamics.hold import hold
from ..dynamics.simulate import SimulationResult, simulate
from ..dynamics.trajectories import MOTIONS, motion_axis, primitive_motion
from ..dynamics.units import N_MM_PER_MG_MM2_S2, inertial_torque_n_mm

__all__ = ["Setting", "PAPER", "run_experiments"]

#: Numbers the paper states (section IV-B).
PAPER = {
    "adduction_tz_mg_mm2_s2": 4.8e4,
    "two_muscle_depression_drift_deg": 0.86,
    "duration_s": 0.1,
}
_TWO_OFF = ["LR", "MR", "SR", "IO"]


@dataclass(frozen=True)
class Setting:
    """Reproduction settings: trajectory amplitude (deg at the end of ``duration_s``), step (s), hold sweep."""

    angle_deg: float = 10.0
    duration_s: float = 0.1
    dt_s: float = 1e-3
    hold_step_deg: float = 5.0
    hold_range_deg: float = 40.0
    short: bool = False

    @classmethod
    def quick(cls) -> Setting:
        """A short setting for tests: 10 steps, a coarse hold sweep."""
        return cls(dt_s=1e-2, hold_step_deg=20.0, short=True)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _xy_exact(model: EyeModel) -> dict[str, Any]:
    G = model.moment_matrix()
    idx = [model.index("IR"), model.index("SO")]
    d = motion_axis("depression", model.eye)
    x = np.linalg.solve(G[:2, idx], d[:2])
    produced = G[:, idx] @ x
    return {"forces": {"IR": float(x[0]), "SO": float(x[1])}, "produced_torque": produced.tolist(),
            "z_per_unit_x": float(produced[2] / abs(produced[0]))}


def _static_two_muscle(model: EyeModel) -> dict[str, Any]:
    from .._api import allocate

    d = motion_axis("depression", model.eye)
    G = model.moment_matrix()
    A = np.zeros((len(_TWO_OFF), model.n_muscles))
    for r, m in enumerate(_TWO_OFF):
        A[r, model.index(m)] = 1.0
    # Eq. 9 as printed: one least squares over torque and switch-off rows together.
    F_lit = np.linalg.pinv(np.vstack([G, A])) @ np.concatenate([d, np.zeros(len(_TWO_OFF))])
    prod_lit = G @ F_lit
    hard = allocate(d, strategy="pseudo_inverse", model=model, muscles_off=_TWO_OFF)
    return {
        "eq9_printed": {"forces": dict(zip(model.muscles, F_lit.tolist())), "produced_torque": prod_lit.tolist(),
                        "residual": (d - prod_lit).tolist(),
                        "negative": [m for m, f in zip(model.muscles, F_lit) if f < -1e-9],
                        "z_per_unit_x": float(prod_lit[2] / abs(prod_lit[0]))},
        "two_muscle": {"forces": hard.forces_by_muscle, "produced_torque": hard.produced_torque.tolist(),
                       "residual": hard.residual.tolist(), "status": hard.status,
                       "z_per_unit_x": float(hard.produced_torque[2] / abs(hard.produced_torque[0]))},
        "xy_exact": _xy_exact(model),
    }


def run_experiments(model: EyeModel, setting: Setting | None = None) -> dict[str, Any]:
    """Run every analysis and simulation of the report. Returns a dict of results (simulations as
    :class:`SimulationResult`)."""
    s = setting or Setting()
    out: dict[str, Any] = {"setting": s.to_dict(), "model": model.name, "eye": model.eye, "wrap": model.wrap}
    out["roles"] = muscle_roles(model)
    out["motions"] = all_motions(model)
    out["two_muscle_static"] = _static_two_muscle(model)
    inertia = model.inertia_kg_mm2
    alpha = 2.0 * np.radians(s.angle_deg) / s.duration_s**2
    alpha_paper = PAPER["adduction_tz_mg_mm2_s2"] * N_MM_PER_MG_MM2_S2 / (1e-3 * inertia)
    out["alpha_rad_s2"] = alpha
    out["alpha_paper_rad_s2"] = alpha_paper
    out["inertia_kg_mm2"] = inertia

    def traj(motion: str, a: float):
        return primitive_motion(motion, acceleration_rad_s2=a, duration_s=s.duration_s, dt_s=s.dt_s, eye=model.eye)

    sims: dict[str, SimulationResult] = {}
    sims["adduction"] = simulate(traj("adduction", alpha), strategy="pseudo_inverse", model=model, group="adduction")
    sims["depression_three"] = simulate(traj("depression", alpha), strategy="pseudo_inverse", model=model,
                                        group="depression")
    sims["depression_two"] = simulate(traj("depression", alpha), strategy="pseudo_inverse", model=model,
                                      muscles_off=_TWO_OFF)
    sims["depression_two_paper_alpha"] = simulate(traj("depression", alpha_paper), strategy="pseudo_inverse",
                                                  model=model, muscles_off=_TWO_OFF)
    sims["adduction_paper_alpha"] = simulate(traj("adduction", alpha_paper), strategy="pseudo_inverse", model=model,
                                             group="adduction")
    # Beyond the paper: the same Adduction against orbital tissue with Hill-type muscles.
    sims["adduction_loaded_group"] = simulate(traj("adduction", alpha), strategy="pseudo_inverse", model=model,
                                              group="adduction", physiology=True, tissue=True)
    sims["adduction_loaded_qp"] = simulate(traj("adduction", alpha), strategy="nonnegative_qp", model=model,
                                           physiology=True, tissue=True)
    out["simulations"] = sims
    out["adduction_tz_n_mm"] = float(inertial_torque_n_mm(inertia, alpha * motion_axis("adduction", model.eye))[2])

    gz = np.arange(-s.hold_range_deg, s.hold_range_deg + 1e-9, s.hold_step_deg)
    out["hold_gazes_deg"] = gz
    out["holds"] = [hold({"horizontal_deg": float(h), "vertical_deg": 0.0}, model=model) for h in gz]

    sens = {}
    for name in ("miller_demer", "volkmann"):
        for wrap in ("virtual_globe", "globe"):
            mm = EyeModel.named(name, eye=model.eye, wrap=wrap)
            sens[f"{name}/{wrap}"] = {mo: table4_group(mm, mo)["status"] for mo in MOTIONS}
    out["sensitivity"] = sens
    return out
