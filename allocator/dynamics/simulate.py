"""Forward simulation of the globe driven by allocated muscle forces (the paper's section IV-B).

At every step k, at the current orientation R_k (globe → head) and angular velocity ω_k (rad/s):

1. G is recomputed from :meth:`EyeModel.moment_matrix_at` (and, with physiology, the muscle lengths,
   length-scaled bounds and passive tensions, :mod:`.physiology`);
2. the net torque the muscles must produce is the planned one plus what the passive tissue takes away,
   ``T_k = I_c α_k + k φ_k + c (ω_k + α_k Δt)`` (N·mm; I_c = 10⁻³ I with I in kg·mm²; the viscous term
   uses the end-of-step velocity the plan calls for, matching the implicit step below) — a feed-forward
   ("computed torque") command from the simulated state, with no feedback on tracking error, so any
   torque the allocation cannot produce accumulates as drift (the paper's 0.86° effect);
3. the chosen strategy allocates it (:func:`.allocation.allocate_at`); the forces are applied as
   computed (a negative force of ``pseudo_inverse`` pushes: it is reported, never clipped);
4. (R, ω) advance under the produced torque G F + T_pm − k φ_k with the implicit viscous step of
   :func:`.integrator.step`.

When the allocation is exact the globe follows the plan exactly (to rounding): α_k is reached.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .._api import resolve_model
from .._errors import OptionError
from .._model import EyeModel
from .allocation import allocate_at, kinematics
from .integrator import step
from .physiology import parse_physiology, rest_lengths
from .tissue import elastic_torque, parse_tissue
from .trajectories import Trajectory
from .units import N_MM_PER_KG_MM2_S2

__all__ = ["SimulationResult", "simulate"]

FORMATS = ("parquet", "csv")


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Per-step outputs. State arrays have N+1 rows (times t₀…t_N); step arrays N rows (forces applied
    over [t_k, t_{k+1})). Per-muscle axes follow :attr:`muscles`; head frame; units in the names:

    ``rotation`` (N+1, 3, 3), ``quaternion`` (N+1, 4) scalar-last, ``rotation_vector_deg`` from primary,
    ``omega_rad_s``, ``length_mm``, ``length_change_mm`` (from t₀, the paper's Fig. 7b),
    ``rotation_from_start_deg`` (rotation vector of R_k R₀ᵀ), ``on_axis_deg`` / ``off_axis_deg`` (its
    component along / perpendicular to the intended axis, NaN without one), ``tracking_error_deg``
    (angle of R_k R_planned,kᵀ, NaN without a plan), ``orthonormality_error`` (max |RᵀR − I|);
    ``forces_N`` (LR-equivalent F), ``active_tensions_N`` (λF), ``passive_tensions_N``, ``tensions_N``,
    ``upper_N``, ``status``, ``requested_torque_n_mm`` (net, step 2), ``produced_torque_n_mm`` (G F + T_pm),
    ``residual_n_mm`` (requested − produced), ``muscle_torque_n_mm`` (N, n, 3) each muscle's torque
    g_i(F_i + P_i/λ_i) (the paper's Figs 8, 10, 12), ``tissue_elastic_n_mm``, ``tissue_viscous_n_mm``
    (at ω_{k+1}), ``planned_acceleration_rad_s2``, ``acceleration_rad_s2`` (achieved, (ω_{k+1} − ω_k)/Δt).
    """

    muscles: tuple[str, ...]
    model: str
    eye: str
    strategy: str
    options: dict[str, Any]
    physiology: dict[str, Any] | None
    tissue: dict[str, Any] | None
    trajectory: dict[str, Any]
    axis: np.ndarray | None
    times: np.ndarray
    rotation: np.ndarray
    quaternion: np.ndarray
    rotation_vector_deg: np.ndarray
    omega_rad_s: np.ndarray
    length_mm: np.ndarray
    length_change_mm: np.ndarray
    rotation_from_start_deg: np.ndarray
    on_axis_deg: np.ndarray
    off_axis_deg: np.ndarray
    tracking_error_deg: np.ndarray
    orthonormality_error: np.ndarray
    forces_N: np.ndarray
    active_tensions_N: np.ndarray
    passive_tensions_N: np.ndarray
    tensions_N: np.ndarray
    upper_N: np.ndarray
    status: np.ndarray
    requested_torque_n_mm: np.ndarray
    produced_torque_n_mm: np.ndarray
    residual_n_mm: np.ndarray
    muscle_torque_n_mm: np.ndarray
    tissue_elastic_n_mm: np.ndarray
    tissue_viscous_n_mm: np.ndarray
    planned_acceleration_rad_s2: np.ndarray
    acceleration_rad_s2: np.ndarray
    solve_time_s: float
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def n_steps(self) -> int:
        return int(self.forces_N.shape[0])

    @property
    def off_axis_angle_deg(self) -> np.ndarray:
        """|off-axis rotation| (N+1,) degrees."""
        return np.linalg.norm(self.off_axis_deg, axis=1)

    def status_counts(self) -> dict[str, int]:
        vals, counts = np.unique(self.status.astype(str), return_counts=True)
        return {str(v): int(c) for v, c in zip(vals, counts)}

    def __str__(self) -> str:
        """A short summary with units: trajectory, strategy and model, steps and statuses, final rotation
        (deg), off-axis and tracking errors (deg) where defined, worst residual (N·mm), peak tension per
        muscle (N)."""
        counts = ", ".join(f"{k} {v}" for k, v in self.status_counts().items())
        from .._rounding import round_array  # round-off (1e-17°) shown as 0, not as machine-dependent digits

        rot = ", ".join(f"{v:.3g}" for v in round_array(self.rotation_from_start_deg[-1]).tolist())
        lines = [f"simulation of {self.trajectory.get('name', '?')} · {self.strategy} · model {self.model}, "
                 f"{self.eye} eye · {self.n_steps} steps to t = {float(self.times[-1]):g} s · {counts}",
                 f"final rotation from start [{rot}] deg (head frame)"]
        angles = []
        if np.isfinite(self.off_axis_angle_deg[-1]):
            angles.append(f"off-axis {float(round_array(self.off_axis_angle_deg[-1])):.3g} deg")
        if np.isfinite(self.tracking_error_deg[-1]):
            angles.append(f"tracking error {float(round_array(self.tracking_error_deg[-1])):.3g} deg")
        res = float(np.linalg.norm(self.residual_n_mm, axis=1).max())
        angles.append(f"largest residual {res:.3g} N·mm" if res >= 1e-12 else "largest residual < 1e-12 N·mm")
        lines.append(" · ".join(angles))
        width = max(len(m) for m in self.muscles)
        lines.append("peak tension (N):")
        lines += [f"  {m:<{width}}  {v:9.6f}" for m, v in zip(self.muscles, self.tensions_N.max(axis=0).tolist())]
        return "\n".join(lines)

    def __repr__(self) -> str:
        return (f"SimulationResult(trajectory={self.trajectory.get('name')!r}, strategy={self.strategy!r}, "
                f"model={self.model!r}, eye={self.eye!r}, n_steps={self.n_steps}, status={self.status_counts()!r})")

    def summary(self) -> dict[str, Any]:
        """Headline numbers (JSON-ready): final angles (deg), worst residual (N·mm), statuses."""
        res = np.linalg.norm(self.residual_n_mm, axis=1)
        return {
            "model": self.model,
            "eye": self.eye,
            "strategy": self.strategy,
            "options": self.options,
            "physiology": self.physiology,
            "tissue": self.tissue,
            "trajectory": self.trajectory,
            "n_steps": self.n_steps,
            "t_end_s": float(self.times[-1]),
            "final_rotation_from_start_deg": self.rotation_from_start_deg[-1].tolist(),
            "final_on_axis_deg": float(self.on_axis_deg[-1]),
            "final_off_axis_deg": self.off_axis_deg[-1].tolist(),
            "final_off_axis_angle_deg": float(self.off_axis_angle_deg[-1]),
            "final_tracking_error_deg": float(self.tracking_error_deg[-1]),
            "max_residual_norm_n_mm": float(res.max()),
            "mean_residual_n_mm": self.residual_n_mm.mean(axis=0).tolist(),
            "max_tension_N": dict(zip(self.muscles, self.tensions_N.max(axis=0).tolist())),
            "min_force_N": dict(zip(self.muscles, self.forces_N.min(axis=0).tolist())),
            "max_orthonormality_error": float(self.orthonormality_error.max()),
            "status_counts": self.status_counts(),
            "solve_time_s": self.solve_time_s,
        }

    def columns(self) -> dict[str, np.ndarray]:
        """Flat columns of length N+1 (step quantities NaN / "" on the last row, which has no step)."""
        N = self.n_steps

        def pad(a: np.ndarray) -> np.ndarray:
            out = np.full((N + 1,) + a.shape[1:], np.nan)
            out[:N] = a
            return out

        cols: dict[str, np.ndarray] = {"t_s": self.times}
        for j, c in enumerate("xyzw"):
            cols[f"q_{c}"] = self.quaternion[:, j]
        for j, a in enumerate("xyz"):
            cols[f"rotvec_{a}_deg"] = self.rotation_vector_deg[:, j]
        for j, a in enumerate("xyz"):
            cols[f"omega_{a}_rad_s"] = self.omega_rad_s[:, j]
        for j, a in enumerate("xyz"):
            cols[f"from_start_{a}_deg"] = self.rotation_from_start_deg[:, j]
        cols["on_axis_deg"] = self.on_axis_deg
        for j, a in enumerate("xyz"):
            cols[f"off_axis_{a}_deg"] = self.off_axis_deg[:, j]
        cols["off_axis_angle_deg"] = self.off_axis_angle_deg
        cols["tracking_error_deg"] = self.tracking_error_deg
        cols["orthonormality_error"] = self.orthonormality_error
        for i, m in enumerate(self.muscles):
            cols[f"length_{m}_mm"] = self.length_mm[:, i]
            cols[f"length_change_{m}_mm"] = self.length_change_mm[:, i]
        for name, arr in (("force", self.forces_N), ("active_tension", self.active_tensions_N),
                          ("passive_tension", self.passive_tensions_N), ("tension", self.tensions_N),
                          ("upper", self.upper_N)):
            p = pad(arr)
            for i, m in enumerate(self.muscles):
                cols[f"{name}_{m}_N"] = p[:, i]
        for name, arr in (("requested", self.requested_torque_n_mm), ("produced", self.produced_torque_n_mm),
                          ("residual", self.residual_n_mm), ("tissue_elastic", self.tissue_elastic_n_mm),
                          ("tissue_viscous", self.tissue_viscous_n_mm)):
            p = pad(arr)
            for j, a in enumerate("xyz"):
                cols[f"{name}_{a}_n_mm"] = p[:, j]
        mt = pad(self.muscle_torque_n_mm)
        for i, m in enumerate(self.muscles):
            for j, a in enumerate("xyz"):
                cols[f"torque_{m}_{a}_n_mm"] = mt[:, i, j]
        for name, arr in (("planned_alpha", self.planned_acceleration_rad_s2), ("alpha", self.acceleration_rad_s2)):
            p = pad(arr)
            for j, a in enumerate("xyz"):
                cols[f"{name}_{a}_rad_s2"] = p[:, j]
        cols["status"] = np.array(list(self.status.astype(str)) + [""], dtype=object)
        return cols

    def to_table(self):
        """The columns as a :class:`pyarrow.Table` (schema metadata: model, strategy, units note)."""
        import json

        import pyarrow as pa

        cols = self.columns()
        arrays = {k: pa.array(v.tolist() if v.dtype == object else v) for k, v in cols.items()}
        meta = {"summary": json.dumps(self.summary()), "units": "s, deg, rad/s, rad/s², mm, N, N·mm; head frame"}
        return pa.table(arrays).replace_schema_metadata(meta)

    def write(self, path: str | Path, fmt: str | None = None) -> Path:
        """Write the table as Parquet or CSV (``fmt`` or the file suffix)."""
        import pyarrow.csv as pacsv
        import pyarrow.parquet as pq

        p = Path(path)
        f = fmt or p.suffix.lower().lstrip(".")
        if f not in FORMATS:
            raise OptionError("format", f"unknown output format {f!r}", choices=FORMATS)
        p.parent.mkdir(parents=True, exist_ok=True)
        table = self.to_table()
        if f == "parquet":
            pq.write_table(table, p)
        else:
            pacsv.write_csv(table, p)
        return p


#: :func:`simulate` reports its progress every this many steps.
PROGRESS_STEPS = 100


def simulate(
    trajectory: Trajectory,
    *,
    strategy: str = "nonnegative_qp",
    model: EyeModel | str | None = None,
    eye: str | None = None,
    physiology: Any = False,
    tissue: Any = False,
    progress: Callable[[int, int, str], None] | None = None,
    **options: Any,
) -> SimulationResult:
    """Simulate ``trajectory`` with the chosen strategy allocating at every step (module docstring).

    ``physiology``/``tissue``: off by default (the paper's plain I θ̈ = T); ``True`` or a mapping turns
    them on (see :func:`.physiology.parse_physiology`, :func:`.tissue.parse_tissue`). ``options`` are the
    strategy's. Inertia: uniform solid sphere of the model's globe (7.5 g, 11.99 mm → 0.4313 kg·mm²).
    ``progress(done, total, what)``: steps simulated of the trajectory's steps, before the first and
    every :data:`PROGRESS_STEPS` steps after.
    """
    if not isinstance(trajectory, Trajectory):
        raise OptionError("trajectory", f"must be a Trajectory, got {type(trajectory).__name__}")
    m = resolve_model(model, eye)
    params = parse_physiology(physiology)
    tparams = parse_tissue(tissue, m.globe_radius_mm)
    c_visc = 0.0 if tparams is None else tparams.viscous_n_mm_s_per_rad
    inertia = m.inertia_kg_mm2
    i_c = N_MM_PER_KG_MM2_S2 * inertia
    N, n = trajectory.n_steps, m.n_muscles
    dts = trajectory.dt

    from scipy.spatial.transform import Rotation  # here: scipy.spatial costs 0.3 s at import

    rots = [Rotation.from_matrix(trajectory.rotation0)]
    omega = np.zeros((N + 1, 3))
    omega[0] = trajectory.omega0
    F = np.zeros((N, n))
    act_t = np.zeros((N, n))
    pas_t = np.zeros((N, n))
    upper = np.zeros((N, n))
    status = np.empty(N, dtype=object)
    req = np.zeros((N, 3))
    prod = np.zeros((N, 3))
    resid = np.zeros((N, 3))
    mtorque = np.zeros((N, n, 3))
    t_el = np.zeros((N, 3))
    t_visc = np.zeros((N, 3))
    lengths = np.zeros((N + 1, n))
    rest = rest_lengths(m)
    t0 = time.perf_counter()
    what = f"simulating · steps of {trajectory.name}"
    for k in range(N):
        if progress is not None and k % PROGRESS_STEPS == 0:
            progress(k, N, what)
        R = rots[k].as_matrix()
        dt = float(dts[k])
        alpha = trajectory.acceleration[k]
        kin = kinematics(m, R, params, rest)
        lengths[k] = kin.length
        el = elastic_torque(tparams, R[None])[0] if tparams is not None else np.zeros(3)
        net = i_c * alpha - el + c_visc * (omega[k] + alpha * dt)
        res = allocate_at(m, R, net, strategy=strategy, options=options, physiology=params, kin=kin,
                          tissue_torque=el, tissue=tparams)
        a = res.allocation
        F[k], act_t[k], pas_t[k], upper[k] = a.forces, a.tensions, res.passive_tensions, res.upper
        status[k] = a.status
        req[k] = net
        produced = np.asarray(a.produced_torque) + res.passive_torque
        prod[k] = produced
        resid[k] = net - produced
        # Each muscle's torque: column g_i times its LR-equivalent pull F_i + P_i/λ_i.
        mtorque[k] = (kin.G * (np.asarray(a.forces) + res.passive_tensions / m.lam)[None, :]).T
        t_el[k] = el
        r1, w1 = step(rots[k], omega[k], produced + el, dt, inertia, c_visc)
        rots.append(r1)
        omega[k + 1] = w1
        t_visc[k] = -c_visc * w1
    elapsed = time.perf_counter() - t0
    if progress is not None:
        progress(N, N, what)

    R_all = Rotation.concatenate(rots)
    mats = R_all.as_matrix()
    lengths[N] = m.paths_at(mats[N:]).length[0]
    from_start = np.degrees((R_all * rots[0].inv()).as_rotvec())
    axis = trajectory.axis
    if axis is not None:
        on = from_start @ axis
        off = from_start - on[:, None] * axis[None, :]
    else:
        on = np.full(N + 1, np.nan)
        off = np.full((N + 1, 3), np.nan)
    if trajectory.planned is not None:
        err = np.degrees((R_all * Rotation.from_matrix(trajectory.planned).inv()).magnitude())
    else:
        err = np.full(N + 1, np.nan)
    ortho = np.abs(np.einsum("kji,kjl->kil", mats, mats) - np.eye(3)).max(axis=(1, 2))
    start = lengths[0]  # Fig. 7b plots length changes from the start of the motion
    return SimulationResult(
        muscles=m.muscles,
        model=m.name,
        eye=m.eye,
        strategy=strategy,
        options=dict(options),
        physiology=None if params is None else params.to_dict(),
        tissue=None if tparams is None else tparams.to_dict(),
        trajectory=trajectory.to_dict(),
        axis=axis,
        times=np.asarray(trajectory.times, dtype=float),
        rotation=mats,
        quaternion=R_all.as_quat(),
        rotation_vector_deg=np.degrees(R_all.as_rotvec()),
        omega_rad_s=omega,
        length_mm=lengths,
        length_change_mm=lengths - start[None, :],
        rotation_from_start_deg=from_start,
        on_axis_deg=on,
        off_axis_deg=off,
        tracking_error_deg=err,
        orthonormality_error=ortho,
        forces_N=F,
        active_tensions_N=act_t,
        passive_tensions_N=pas_t,
        tensions_N=act_t + pas_t,
        upper_N=upper,
        status=status,
        requested_torque_n_mm=req,
        produced_torque_n_mm=prod,
        residual_n_mm=resid,
        muscle_torque_n_mm=mtorque,
        tissue_elastic_n_mm=t_el,
        tissue_viscous_n_mm=t_visc,
        planned_acceleration_rad_s2=np.asarray(trajectory.acceleration, dtype=float),
        acceleration_rad_s2=np.diff(omega, axis=0) / dts[:, None],
        solve_time_s=elapsed,
        extra={"rest_length_mm": rest.tolist(), "inertia_kg_mm2": inertia},
    )
