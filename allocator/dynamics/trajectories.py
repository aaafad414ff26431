"""Trajectories to simulate: planned angular accelerations, held constant over each time step.

A :class:`Trajectory` holds N steps on times t₀ < … < t_N (s), the angular acceleration α_k (rad/s²,
head frame) applied over [t_k, t_{k+1}), the initial orientation R₀ (globe → head, primary = identity)
and angular velocity ω₀ (rad/s, head frame), and optionally the intended rotation axis (for the
accumulated off-axis rotation) and the planned orientations (N + 1, 3, 3) (for the tracking error).

Constructors:

* :func:`primitive_motion` — the paper's protocol (section IV-B): constant angular acceleration for
  0.1 s about the axis of a primitive motion, from primary position at rest. The paper does not state
  the acceleration; give ``angle_deg`` (the rotation reached at the end, α = 2θ/T²) or
  ``acceleration_rad_s2``.
* :func:`acceleration_profile` — user-given α samples.
* :func:`gaze_profile` — user-given gazes (Fick angles, Listing's law; or rotation matrices) at key
  times, interpolated to an orientation R(t) with angular velocity ω(t); α_k = (ω(t_{k+1}) − ω(t_k))/Δt
  so that the held accelerations reproduce ω at every step boundary. Two interpolations
  (``interpolation=``):

  - ``"pchip"`` (default): shape-preserving. Each component of the rotation vector r(t) (head frame,
    degrees; R = exp([r]×)) is a piecewise cubic Hermite curve through the keys whose interior slopes
    are Fritsch–Carlson's (scipy :class:`~scipy.interpolate.PchipInterpolator`) and whose end slopes
    are zero. So the eye is at rest at the first and last key (ω = 0 there); between two equal keys
    it stays exactly still (a held segment is held); between keys each component moves monotonically
    and never beyond them (no overshoot). Listing's law holds along the whole path, not just at the
    keys: Listing rotation vectors lie in the head's x–z plane, and so does any blend of them. The
    price is that α jumps at the keys (ω is only C¹ in r, α piecewise continuous): the trajectory of a
    real saccade, which starts and stops at rest, rather than of a smooth pursuit.
  - ``"spline"``: the rotation spline of scipy (:class:`~scipy.spatial.transform.RotationSpline`),
    C² (continuous α), but it overshoots between keys, e.g. to 10.9° on the profile
    ``0,0,0 / 0.05,5,2 / 0.1,10,4 / 0.2,10,4`` (t_s, h°, v°) whose largest key is 10°, and starts and
    ends moving.
* :func:`load_profile` — either profile from a CSV/Parquet file.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # scipy.interpolate and scipy.spatial are imported where used: 0.3 s at import
    from scipy.interpolate import CubicHermiteSpline

from .._errors import GazeError, OptionError
from .._gaze import gaze_rotations
from .._groups import GROUPS, paper_table4

__all__ = [
    "Trajectory",
    "MOTIONS",
    "motion_axis",
    "primitive_motion",
    "acceleration_profile",
    "gaze_profile",
    "load_profile",
    "INTERPOLATIONS",
]

#: Gaze-profile interpolations (see the module docstring); the first is the default.
INTERPOLATIONS = ("pchip", "spline")

#: The six primitive motions (the paper's Table 4 groups).
MOTIONS = GROUPS
PAPER_DURATION_S = 0.1


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Planned motion; see the module docstring. Shapes: ``times`` (N+1,), ``acceleration`` (N, 3)."""

    name: str
    times: np.ndarray
    acceleration: np.ndarray
    rotation0: np.ndarray
    omega0: np.ndarray
    axis: np.ndarray | None = None
    planned: np.ndarray | None = None
    description: str = ""

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=float)
        a = np.asarray(self.acceleration, dtype=float)
        if t.ndim != 1 or t.size < 2:
            raise OptionError("trajectory.times", "needs at least two times (s)")
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise OptionError("trajectory.times", "must be finite and strictly increasing (s)")
        if a.shape != (t.size - 1, 3) or not np.all(np.isfinite(a)):
            raise OptionError("trajectory.acceleration", f"must be finite with shape ({t.size - 1}, 3) rad/s², got {a.shape}")

    @property
    def n_steps(self) -> int:
        return int(self.acceleration.shape[0])

    @property
    def dt(self) -> np.ndarray:
        return np.diff(self.times)

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "description": self.description,
            "n_steps": self.n_steps,
            "t_start_s": float(self.times[0]),
            "t_end_s": float(self.times[-1]),
            "axis": None if self.axis is None else self.axis.tolist(),
            "omega0_rad_s": self.omega0.tolist(),
            "rotation0": self.rotation0.tolist(),
        }


def motion_axis(motion: str, eye: str = "right") -> np.ndarray:
    """Unit axis (head frame) of a primitive motion: the paper's Table 4 torque direction for a right
    eye; for a left eye the y and z senses flip (mirror image: +z is abduction, +y intorsion)."""
    if motion not in MOTIONS:
        raise OptionError("motion", f"unknown primitive motion {motion!r}", choices=MOTIONS)
    if eye not in ("right", "left"):
        raise OptionError("eye", f"unknown eye {eye!r}", choices=("right", "left"))
    d = np.asarray(paper_table4()["groups"][motion]["torque_direction"], dtype=float)
    if eye == "left":
        d = d * np.array([1.0, -1.0, -1.0])
    return d / np.linalg.norm(d)


def _steps(duration_s: float, dt_s: float) -> np.ndarray:
    for name, v in (("duration_s", duration_s), ("dt_s", dt_s)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v <= 0:
            raise OptionError(name, f"must be a finite number > 0 (s), got {v!r}")
    n = int(round(duration_s / dt_s))
    if n < 1 or abs(n * dt_s - duration_s) > 1e-9 * max(1.0, duration_s):
        raise OptionError("dt_s", f"must divide duration_s ({duration_s} s) into a whole number of steps")
    if n > 1_000_000:
        raise OptionError("dt_s", f"gives {n} steps; at most 1,000,000")
    return np.linspace(0.0, duration_s, n + 1)


def primitive_motion(
    motion: str,
    *,
    angle_deg: float | None = 10.0,
    acceleration_rad_s2: float | None = None,
    duration_s: float = PAPER_DURATION_S,
    dt_s: float = 1e-3,
    eye: str = "right",
) -> Trajectory:
    """Constant angular acceleration about a primitive motion's axis from rest in primary position.

    ``acceleration_rad_s2`` (> 0) wins over ``angle_deg``; otherwise α = 2·angle/duration² so that the
    globe has turned ``angle_deg`` at ``duration_s``. Planned orientation: ``exp(½ α t² â)``.
    """
    axis = motion_axis(motion, eye)
    times = _steps(duration_s, dt_s)
    if acceleration_rad_s2 is not None:
        a = acceleration_rad_s2
        if isinstance(a, bool) or not isinstance(a, (int, float)) or not np.isfinite(a) or a <= 0:
            raise OptionError("acceleration_rad_s2", f"must be a finite number > 0 (rad/s²), got {a!r}")
        alpha = float(a)
    else:
        if angle_deg is None or isinstance(angle_deg, bool) or not np.isfinite(angle_deg) or angle_deg <= 0:
            raise OptionError("angle_deg", f"must be a finite number > 0 (degrees), got {angle_deg!r}")
        if angle_deg > 60:
            raise OptionError("angle_deg", "must be at most 60 degrees (beyond the oculomotor range)")
        alpha = 2.0 * np.radians(angle_deg) / duration_s**2
    from scipy.spatial.transform import Rotation

    acc = np.tile(alpha * axis, (times.size - 1, 1))
    planned = Rotation.from_rotvec(np.outer(0.5 * alpha * times**2, axis)).as_matrix()
    return Trajectory(
        name=motion,
        times=times,
        acceleration=acc,
        rotation0=np.eye(3),
        omega0=np.zeros(3),
        axis=axis,
        planned=planned,
        description=f"{motion}: constant {alpha:.6g} rad/s² about {np.round(axis, 6).tolist()} for {duration_s:g} s "
        f"({np.degrees(0.5 * alpha * duration_s**2):.6g}° at the end)",
    )


def acceleration_profile(
    acceleration_rad_s2: Any,
    *,
    times_s: Any = None,
    dt_s: float | None = None,
    omega0_rad_s: Any = (0.0, 0.0, 0.0),
    rotation0: Any = None,
    axis: Any = None,
    name: str = "acceleration_profile",
) -> Trajectory:
    """User-given accelerations (N, 3) rad/s² held over the steps of ``times_s`` (N+1,) or of a uniform
    ``dt_s``. ``rotation0`` is a gaze (any single form) or None (primary position)."""
    acc = np.asarray(acceleration_rad_s2, dtype=float)
    if acc.ndim != 2 or acc.shape[1] != 3 or acc.shape[0] < 1:
        raise OptionError("acceleration_rad_s2", f"must have shape (N, 3) rad/s², got {acc.shape}")
    if times_s is not None:
        times = np.asarray(times_s, dtype=float)
    elif dt_s is not None:
        times = _steps(dt_s * acc.shape[0], dt_s)
    else:
        raise OptionError("dt_s", "give times_s (N+1 values, s) or dt_s (s)")
    R0 = gaze_rotations(rotation0, "right", "rotation0")[0][0] if rotation0 is not None else np.eye(3)
    w0 = np.asarray(omega0_rad_s, dtype=float)
    if w0.shape != (3,) or not np.all(np.isfinite(w0)):
        raise OptionError("omega0_rad_s", "must be three finite numbers (rad/s, head frame)")
    ax = None
    if axis is not None:
        ax = np.asarray(axis, dtype=float)
        if ax.shape != (3,) or not np.isfinite(ax).all() or np.linalg.norm(ax) == 0:
            raise OptionError("axis", "must be a nonzero 3-vector (head frame)")
        ax = ax / np.linalg.norm(ax)
    return Trajectory(name=name, times=times, acceleration=acc, rotation0=R0, omega0=w0, axis=ax,
                      description=f"user acceleration profile, {acc.shape[0]} steps")


def _skew(r: np.ndarray) -> np.ndarray:
    """[r]× for r (N, 3): (N, 3, 3)."""
    K = np.zeros(r.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -r[..., 2], r[..., 1], -r[..., 0]
    return K - np.swapaxes(K, -1, -2)


def space_angular_velocity(rotvec_rad: np.ndarray, rate_rad_s: np.ndarray) -> np.ndarray:
    """ω (N, 3) rad/s, head frame, of R(t) = exp([r(t)]×) moving with ṙ: ω = J(r) ṙ, with the left
    Jacobian of SO(3) J(r) = I + (1 − cos θ)/θ² [r]× + (θ − sin θ)/θ³ [r]×², θ = |r| (J = I at r = 0)."""
    theta = np.linalg.norm(rotvec_rad, axis=-1)[..., None, None]
    small = theta < 1e-8
    t = np.where(small, 1.0, theta)
    # Series limits 1/2 and 1/6 at θ → 0 (to O(θ²)).
    c1 = np.where(small, 0.5, (1.0 - np.cos(t)) / t**2)
    c2 = np.where(small, 1.0 / 6.0, (t - np.sin(t)) / t**3)
    K = _skew(rotvec_rad)
    J = np.eye(3) + c1 * K + c2 * (K @ K)
    return np.einsum("nij,nj->ni", J, rate_rad_s)


def _pchip_at_rest(t_key: np.ndarray, y: np.ndarray) -> CubicHermiteSpline:
    """Fritsch–Carlson slopes inside, zero slopes at both ends: monotone between keys, flat where
    two keys are equal, at rest at the ends (see the module docstring)."""
    from scipy.interpolate import CubicHermiteSpline, PchipInterpolator

    slopes = PchipInterpolator(t_key, y, axis=0).derivative()(t_key)
    slopes[0] = 0.0
    slopes[-1] = 0.0
    return CubicHermiteSpline(t_key, y, slopes, axis=0)


def gaze_profile(times_s: Any, gazes: Any, *, dt_s: float = 1e-3, eye: str = "right", name: str = "gaze_profile",
                 interpolation: str = "pchip") -> Trajectory:
    """User-given gazes at key times: ``gazes`` (M, 2) Fick ``[horizontal_deg, vertical_deg]``
    (Listing's law) or (M, 3, 3) rotation matrices, ``times_s`` (M,) increasing, M ≥ 2.

    ``interpolation``: ``"pchip"`` (default; shape-preserving, at rest at the first and last key, no
    overshoot, held segments held) or ``"spline"`` (scipy's C² rotation spline); see the module
    docstring for the maths and the trade-off.
    """
    if interpolation not in INTERPOLATIONS:
        raise OptionError("interpolation", f"unknown interpolation {interpolation!r}", choices=INTERPOLATIONS)
    t_key = np.asarray(times_s, dtype=float)
    if t_key.ndim != 1 or t_key.size < 2 or np.any(np.diff(t_key) <= 0) or not np.isfinite(t_key).all():
        raise GazeError("times_s", "must be at least two strictly increasing finite times (s)")
    rot, _ = gaze_rotations(np.asarray(gazes, dtype=float), eye, "gazes")
    if rot.shape[0] != t_key.size:
        raise GazeError("gazes", f"has {rot.shape[0]} gazes for {t_key.size} times")
    span = t_key[-1] - t_key[0]
    n = max(1, int(np.floor(span / dt_s + 1e-9)))
    times = t_key[0] + dt_s * np.arange(n + 1)
    from scipy.spatial.transform import Rotation, RotationSpline

    if interpolation == "spline":
        spline = RotationSpline(t_key, Rotation.from_matrix(rot))
        planned = spline(times)
        # RotationSpline's rates are in the body frame; the dynamics works in the head (space) frame.
        omega = planned.apply(spline(times, 1))
    else:
        # Rotation vectors are unambiguous here: every gaze is within the gaze limit (< 180°).
        curve = _pchip_at_rest(t_key, Rotation.from_matrix(rot).as_rotvec())
        r = curve(times)
        planned = Rotation.from_rotvec(r)
        omega = space_angular_velocity(r, curve.derivative()(times))
    acc = np.diff(omega, axis=0) / dt_s
    return Trajectory(name=name, times=times, acceleration=acc, rotation0=planned[0].as_matrix(), omega0=omega[0],
                      planned=planned.as_matrix(),
                      description=f"gaze profile through {t_key.size} key gazes ({interpolation} interpolation), "
                                  f"{n} steps of {dt_s:g} s")


def load_profile(path: str | Path, *, dt_s: float = 1e-3, eye: str = "right",
                 interpolation: str | None = None) -> Trajectory:
    """Read a profile table (``.csv`` or ``.parquet``) with a ``t_s`` column and either
    ``horizontal_deg, vertical_deg`` (gaze profile) or ``alpha_x_rad_s2, alpha_y_rad_s2, alpha_z_rad_s2``
    (acceleration held from each row's time to the next; the last row's acceleration is unused).

    ``interpolation`` (gaze profiles: :func:`gaze_profile`'s, default ``"pchip"``) is refused
    (:class:`OptionError`) for an acceleration profile, which is held step by step, not interpolated."""
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    p = Path(path)
    if not p.exists():
        raise OptionError("profile", f"no such file: {p}")
    try:
        table = pq.read_table(p) if p.suffix.lower() == ".parquet" else pacsv.read_csv(p)
    except Exception as exc:  # noqa: BLE001 - any parse failure is a bad input file
        raise OptionError("profile", f"cannot read {p}: {exc}") from None
    cols = {c: np.asarray(table.column(c).to_numpy(), dtype=float) for c in table.column_names}
    if "t_s" not in cols:
        raise OptionError("profile", "needs a t_s column (s)", choices=("t_s",))
    if {"horizontal_deg", "vertical_deg"} <= set(cols):
        return gaze_profile(cols["t_s"], np.stack([cols["horizontal_deg"], cols["vertical_deg"]], axis=1),
                            dt_s=dt_s, eye=eye, name=p.stem, interpolation=interpolation or INTERPOLATIONS[0])
    acc_cols = ("alpha_x_rad_s2", "alpha_y_rad_s2", "alpha_z_rad_s2")
    if set(acc_cols) <= set(cols):
        if interpolation is not None:
            raise OptionError("interpolation", f"{p.name} is an acceleration profile (held from each row to the next, "
                                               "not interpolated); interpolation applies to gaze profiles only")
        acc = np.stack([cols[c] for c in acc_cols], axis=1)[:-1]
        return acceleration_profile(acc, times_s=cols["t_s"], name=p.stem)
    raise OptionError("profile", f"columns {sorted(cols)} are neither a gaze nor an acceleration profile",
                      choices=("t_s,horizontal_deg,vertical_deg", "t_s," + ",".join(acc_cols)))
