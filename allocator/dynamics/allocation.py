"""Allocation under muscle physiology: the ``physiology`` switch of the library.

With physiology on (see :mod:`.physiology`), at the globe's current orientation

* each muscle's upper bound becomes ``min(upper_option, F_max f_L(l̃) / λ)`` (LR-equivalent N), and
* the passive tensions' torque T_pm (N·mm) is part of the balance: the strategy allocates the
  *active* torque ``T − T_pm`` so that active + passive muscle forces produce the net torque T;
* with a tonic activation floor a_t > 0 each muscle's lower bound becomes
  ``max(lower_option, a_t · F_max f_L(l̃) / λ)`` (strategies with a ``lower`` option only).

With it off, this is exactly the core :func:`allocator.allocate` at that orientation (the muscle
lengths are still reported). Torques are N·mm in the head frame (+x elevation, +y extorsion, +z
adduction for a right eye); forces and tensions N.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._api import resolve_model
from .._bounds import upper_bounds, upper_source
from .._errors import OptionError
from .._options import parse_float, per_muscle
from .._gaze import gaze_rotations, normalise_gaze
from .._model import EyeModel
from .._problem import AllocationProblem, as_torques
from .._result import AllocationResult
from ..formulations import get_strategy, make_strategy
from .physiology import HillParameters, muscle_state, parse_physiology, physiology_flags, rest_lengths
from .tissue import TissueParameters

__all__ = ["LoadedAllocation", "allocate_with_physiology", "allocate_at", "kinematics"]


@dataclass(frozen=True, eq=False)
class Kinematics:
    """G (3, n) mm, path lengths and length − rest (n,) mm at one orientation; physiology if computed."""

    G: np.ndarray
    length: np.ndarray
    length_change: np.ndarray
    state: Any = None  # MuscleState with a leading axis of 1, or None


def kinematics(
    model: EyeModel, rotation: np.ndarray, physiology: HillParameters | None, rest: np.ndarray | None = None
) -> Kinematics:
    """G recomputed from :meth:`EyeModel.moment_matrix_at` at ``rotation`` (3, 3) and the muscle lengths
    (``rest`` (n,) mm: the rest lengths, computed from the model when not given)."""
    R = np.asarray(rotation, dtype=float)[None]
    rest = rest_lengths(model) if rest is None else rest
    if physiology is not None:
        st = muscle_state(model, R, physiology, rest)
        return Kinematics(st.G[0], st.length[0], st.length_change[0], st)
    G = model.moment_matrix_at(R)[0]
    length = model.paths_at(R).length[0]
    return Kinematics(G, length, length - rest, None)


@dataclass(frozen=True, eq=False)
class LoadedAllocation:
    """One allocation with passive loads. Per-muscle arrays follow :attr:`muscles`.

    ``torque``: net torque the muscles (active + passive) must produce (N·mm); ``tissue_torque``: the
    orbital tissue's torque that ``torque`` balances (N·mm, zero if tissue is off); ``passive_torque``:
    the passive muscle tensions' torque (N·mm); ``active_torque``: ``torque − passive_torque``, what the
    strategy was asked for; ``allocation``: the strategy's :class:`AllocationResult` (its ``residual`` is
    the unproduced part of the net torque). ``passive_tensions``/``tensions`` (N): passive and total
    (active λF + passive) pull per muscle; ``upper`` (N, LR-equivalent) the bounds used and ``upper_source``
    where they came from (the model's reference maximum force unless ``options.upper`` was given); ``length`` and
    ``length_change`` (mm); ``fiber_length_norm``, ``active_multiplier``, ``passive_multiplier``
    (dimensionless, NaN with physiology off).
    """

    muscles: tuple[str, ...]
    rotation: np.ndarray
    gaze: dict[str, Any] | None
    torque: np.ndarray
    tissue_torque: np.ndarray
    passive_torque: np.ndarray
    active_torque: np.ndarray
    allocation: AllocationResult
    passive_tensions: np.ndarray
    tensions: np.ndarray
    upper: np.ndarray
    upper_source: str
    length: np.ndarray
    length_change: np.ndarray
    fiber_length_norm: np.ndarray
    active_multiplier: np.ndarray
    passive_multiplier: np.ndarray
    physiology: dict[str, Any] | None
    tissue: dict[str, Any] | None

    @property
    def physiology_flags(self) -> list[str]:
        """Muscles whose state is outside the range the physiology describes (empty when physiology is off)."""
        return physiology_flags(self.muscles, self.fiber_length_norm)

    @property
    def status(self) -> str:
        return self.allocation.status

    @property
    def residual(self) -> np.ndarray:
        return self.allocation.residual

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready; per-muscle values keyed by muscle name; units in the key names' docs above."""
        from scipy.spatial.transform import Rotation  # here: scipy.spatial costs 0.3 s at import

        by = lambda a: {m: (None if not np.isfinite(v) else float(v)) for m, v in zip(self.muscles, a)}  # noqa: E731
        return {
            "muscles": list(self.muscles),
            "gaze": self.gaze,
            "rotation_matrix": self.rotation.tolist(),
            "rotation_vector_deg": np.degrees(Rotation.from_matrix(self.rotation).as_rotvec()).tolist(),
            "torque": self.torque.tolist(),
            "tissue_torque": self.tissue_torque.tolist(),
            "passive_torque": self.passive_torque.tolist(),
            "active_torque": self.active_torque.tolist(),
            "tensions": by(self.tensions),
            "active_tensions": by(self.allocation.tensions),
            "passive_tensions": by(self.passive_tensions),
            "upper": by(self.upper),
            "upper_source": self.upper_source,
            "length_mm": by(self.length),
            "length_change_mm": by(self.length_change),
            "fiber_length_norm": by(self.fiber_length_norm),
            "active_multiplier": by(self.active_multiplier),
            "passive_multiplier": by(self.passive_multiplier),
            "physiology": self.physiology,
            "physiology_flags": self.physiology_flags,
            "tissue": self.tissue,
            "status": self.status,
            "residual_torque": self.residual.tolist(),
            "residual_norm": self.allocation.residual_norm,
            "allocation": self.allocation.to_dict(),
        }


def _tonic_lower(strategy: str, options: dict[str, Any], model: EyeModel, tonic: float, state: Any) -> np.ndarray:
    """max(lower option, a_t · F_max f_L / λ) per muscle (LR-equivalent N); the floor scales with f_L
    as the active bound does, so it never exceeds that bound."""
    if not _has_force_lower(get_strategy(strategy)):
        raise OptionError("physiology.tonic_activation",
                          f"needs a strategy with a lower force bound in N; {strategy!r} has none",
                          choices=tuple(n for n in _strategies_with_lower()))
    user = per_muscle("options.lower", options.get("lower"), model, 0.0, lambda f, v: parse_float(f, v, minimum=0.0))
    fmax = np.asarray(model.max_force, dtype=float)
    return np.maximum(user, tonic * fmax * state.active_multiplier[0] / model.lam)


def _strategies_with_lower() -> list[str]:
    from ..formulations import STRATEGIES

    return [name for name, cls in STRATEGIES.items() if _has_force_lower(cls)]


def _has_force_lower(cls: Any) -> bool:
    """Whether the strategy's ``lower`` option is a force in N (the floor is one; recruitment's
    ``lower`` is an activation)."""
    return any(s.name == "lower" and s.unit == "N" for s in cls.options_spec)


def allocate_at(
    model: EyeModel,
    rotation: np.ndarray,
    torque: Any,
    *,
    strategy: str = "nonnegative_qp",
    options: dict[str, Any] | None = None,
    physiology: HillParameters | None = None,
    tissue_torque: np.ndarray | None = None,
    tissue: TissueParameters | None = None,
    gaze: dict[str, Any] | None = None,
    kin: Kinematics | None = None,
) -> LoadedAllocation:
    """Allocate the net torque ``torque`` (3,) N·mm at the orientation ``rotation`` (3, 3).

    ``physiology`` ``None`` = off. ``kin`` lets a caller that already computed the kinematics at this
    orientation (the simulator) pass them in. ``tissue_torque`` is only recorded (the caller has
    already folded it into ``torque``).
    """
    opts = dict(options or {})
    t = as_torques(torque, "torque")[0]
    k = kin if kin is not None else kinematics(model, rotation, physiology)
    n = model.n_muscles
    nan = np.full(n, np.nan)
    passive_t = np.zeros(n)
    passive_torque = np.zeros(3)
    upper = upper_bounds("options.upper", opts.get("upper"), model)
    source = upper_source(opts, model)
    l_norm = fa = fp = nan
    if physiology is not None:
        st = k.state
        l_norm, fa, fp = st.fiber_length_norm[0], st.active_multiplier[0], st.passive_multiplier[0]
        if physiology.active:
            upper = np.minimum(upper, st.upper[0])
            opts["upper"] = upper.tolist()
            source = f"min({source}, length-scaled active bound F_max f_L(l̃)/λ)"
        if physiology.tonic_activation > 0:
            opts["lower"] = _tonic_lower(strategy, opts, model, physiology.tonic_activation, st).tolist()
        if physiology.passive:
            passive_t = st.passive_tension[0]
            passive_torque = st.passive_torque[0]
    active_request = t - passive_torque
    strat = make_strategy(strategy, opts)
    problem = AllocationProblem(model=model, torques=active_request[None], G=k.G[None],
                                gazes=None if gaze is None else (gaze,))
    res = strat.run(problem).row(0)
    return LoadedAllocation(
        muscles=model.muscles,
        rotation=np.asarray(rotation, dtype=float),
        gaze=gaze,
        torque=t,
        tissue_torque=np.zeros(3) if tissue_torque is None else np.asarray(tissue_torque, dtype=float),
        passive_torque=passive_torque,
        active_torque=active_request,
        allocation=res,
        passive_tensions=passive_t,
        tensions=np.asarray(res.tensions) + passive_t,
        upper=upper,
        upper_source=source,
        length=k.length,
        length_change=k.length_change,
        fiber_length_norm=l_norm,
        active_multiplier=fa,
        passive_multiplier=fp,
        physiology=None if physiology is None else physiology.to_dict(),
        tissue=None if tissue is None else tissue.to_dict(),
    )


def allocate_with_physiology(
    torque: Any,
    *,
    strategy: str = "nonnegative_qp",
    model: EyeModel | str | None = None,
    gaze: Any = None,
    eye: str | None = None,
    physiology: Any = True,
    **options: Any,
) -> LoadedAllocation:
    """Like :func:`allocator.allocate` with a ``physiology`` switch (default on, Thelen 2003 curves).

    ``torque`` [x, y, z] N·mm (head frame) is the net torque active + passive muscle forces must make;
    ``physiology``: ``True``/``False`` or a mapping of :class:`HillParameters` fields; ``options`` the
    strategy's (an ``upper`` option is combined with the length-scaled bound by the minimum).
    """
    m = resolve_model(model, eye)
    params = parse_physiology(physiology)
    rot, _ = gaze_rotations(gaze, m.eye)
    return allocate_at(m, rot[0], torque, strategy=strategy, options=options, physiology=params,
                       gaze=normalise_gaze(gaze))
