"""Hill-type muscle force–length physiology (Thelen 2003 curves, rigid tendon).

Curve family: **Thelen 2003** — D. G. Thelen, "Adjustment of muscle mechanics model parameters to
simulate dynamic contractions in older adults", J. Biomech. Eng. 125(1):70–77 (2003), the
force–length relations as implemented in OpenSim's ``Thelen2003Muscle`` (defaults below are its
defaults). With l̃ the fibre length normalised by the optimal fibre length:

* active force–length  ``f_L(l̃) = exp(−(l̃ − 1)² / γ)``, γ = ``active_width`` = 0.45
  (peaks at 1 at l̃ = 1, falls off on both sides);
* passive force–length ``f_PE(l̃) = (exp(k_PE (l̃ − 1)/ε₀) − 1) / (exp(k_PE) − 1)`` for l̃ > 1, else 0;
  k_PE = ``passive_shape`` = 5, ε₀ = ``passive_strain`` = 0.6 (f_PE = 1, i.e. the maximum isometric
  force, at 60 % fibre strain).

Length mapping (rigid tendon at its slack length, no pennation — eye muscles are parallel-fibred):
the musculotendon length is ``L_MT = L_ts + L_opt + (L − L_rest)`` where ``L`` is the geometric path
length of :meth:`EyeModel.paths_at` (origin → pulley → tangent point → arc → insertion, mm) and
``L_rest`` the rest length: the model file's ``rest_length_mm`` or, when absent, the path length in
primary position. So the fibres sit at their optimal length at rest and every path-length change
goes into the fibre: ``l̃ = 1 + (L − L_rest)/L_opt``. The tendon slack length ``L_ts`` cancels out
of l̃ under this rigid-tendon assumption; it only enters the reported ``L_MT``. Consequences: the
passive force is zero at rest and grows with stretch; the active bound peaks at rest.

Forces (N): passive tension ``P_i = F_max,i · f_PE(l̃_i)`` (the pull on the globe); the active upper
bound on the allocator's LR-equivalent force is ``u_i = F_max,i · f_L(l̃_i) / λ_i`` (so the tension
λ_i F_i never exceeds the muscle's length-scaled maximum). Parameters come from the model
(``max_force_N``, ``optimal_fiber_length_mm``, ``tendon_slack_length_mm``: UPAT eye model, Filip et al.
arXiv 1807.07332, Table 2, via docs/model-and-frame.md). The passive torque on the globe is
``T_pm = Σ_i (g_i/λ_i) P_i`` (N·mm, head frame) with g_i the λ-scaled column i of G.

Tonic activation floor (``tonic_activation`` a_t, a fraction of full activation, default 0 = off):
real extraocular muscles never fall silent while the eye fixates. Their motoneurons fire tonically in
every gaze, primary position included, and each muscle holds a tension: Collins, O'Meara & Scott
(J. Physiol. 245:351–369, 1975; tension transducers in series with the horizontal recti of four
patients) found fixation tensions from a minimum of 8–12 g, about 15° outside a muscle's field of
action, to about 40 g at extreme gaze, on a parabola through primary position. With the floor on,
each muscle's active tension is at least ``a_t · F_max,i · f_L(l̃_i)``, i.e. a lower bound on its
LR-equivalent force ``ℓ_i = a_t · u_i`` (a fraction of the active upper bound above), so no muscle is
ever slack and co-contraction appears in primary position. The value
:data:`TONIC_ACTIVATION_COLLINS_1975` = 0.05 (``tonic_activation="collins1975"``) is the low end of that
minimum: 8 gf = 78.5 mN is 5.3 % of the LR's and 5.0 % of the MR's maximum force (1.471 N, 1.574 N).
It is a floor, not a prediction: the measured tension in primary position is at or above it. The
same fraction is used for the vertical recti and the obliques, which Collins et al. did not measure
(an assumption). The default is off because the paper's model (Kim, Imran & Yi 2020) has no tonic
term, its reproduction and every published result of this library are without it, and the value rests
on the horizontal recti of four strabismus patients.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .._errors import ModelError, OptionError
from .._model import EyeModel

__all__ = [
    "FAMILIES",
    "TONIC_ACTIVATION_COLLINS_1975",
    "TONIC_PRESETS",
    "HillParameters",
    "MuscleState",
    "active_force_length",
    "passive_force_length",
    "parse_physiology",
    "rest_lengths",
    "muscle_state",
]

#: Curve families implemented (name → source).
FAMILIES = {"thelen2003": "Thelen, J. Biomech. Eng. 125:70-77 (2003); OpenSim Thelen2003Muscle defaults"}

#: Tonic activation floor (fraction of full activation) from the lowest fixation tension of a human
#: horizontal rectus, 8 gf (Collins, O'Meara & Scott, J. Physiol. 245:351, 1975), over the MR's maximum
#: force 1.574 N (UPAT model): 0.0785 N / 1.574 N = 0.050 (LR: 0.053). See the module docstring.
TONIC_ACTIVATION_COLLINS_1975 = 0.05
#: Named values accepted by ``tonic_activation`` (name → (value, source)).
TONIC_PRESETS = {
    "collins1975": (TONIC_ACTIVATION_COLLINS_1975,
                    "Collins, O'Meara & Scott, J. Physiol. 245:351-369 (1975): fixation tension of the horizontal "
                    "recti at least 8-12 g; 8 gf / MR maximum force 1.574 N = 0.05"),
}


def active_force_length(l_norm: np.ndarray, width: float = 0.45) -> np.ndarray:
    """Thelen 2003 active force–length multiplier ``exp(−(l̃ − 1)²/γ)`` (dimensionless, peak 1 at l̃ = 1)."""
    x = np.asarray(l_norm, dtype=float) - 1.0
    return np.exp(-(x * x) / width)


def passive_force_length(l_norm: np.ndarray, shape: float = 5.0, strain: float = 0.6) -> np.ndarray:
    """Thelen 2003 passive force–length multiplier (dimensionless; 0 for l̃ ≤ 1, 1 at l̃ = 1 + ε₀)."""
    x = np.asarray(l_norm, dtype=float) - 1.0
    # exp of a negative argument would give a (wrong) negative force: slack fibres carry none.
    return np.where(x > 0.0, np.expm1(shape * np.maximum(x, 0.0) / strain) / math.expm1(shape), 0.0)


@dataclass(frozen=True)
class HillParameters:
    """Switch and parameters of the physiology model.

    ``active``: scale each muscle's upper bound by f_L at its current length; ``passive``: add the
    passive tensions' torque to the balance (the allocation supplies T − T_passive). ``active_width``
    γ, ``passive_shape`` k_PE and ``passive_strain`` ε₀ are the Thelen 2003 constants (dimensionless).
    ``tonic_activation`` a_t ∈ [0, 1) (dimensionless, fraction of full activation; default 0 = off):
    every muscle's active tension is at least a_t · F_max · f_L(l̃) (module docstring; 0.05 from
    Collins et al. 1975 is :data:`TONIC_ACTIVATION_COLLINS_1975`).
    """

    family: str = "thelen2003"
    active: bool = True
    passive: bool = True
    active_width: float = 0.45
    passive_shape: float = 5.0
    passive_strain: float = 0.6
    tonic_activation: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["source"] = FAMILIES[self.family]
        # Off (0) is left out, so results without the floor read exactly as before it existed.
        if self.tonic_activation == 0:
            del d["tonic_activation"]
        else:
            d["tonic_source"] = next((src for v, src in TONIC_PRESETS.values() if v == self.tonic_activation),
                                     "user value")
        return d


_FIELDS = ("family", "active", "passive", "active_width", "passive_shape", "passive_strain", "tonic_activation")


def parse_physiology(value: Any, field: str = "physiology") -> HillParameters | None:
    """``None``/``False`` → off; ``True`` → Thelen 2003 defaults; a mapping of :class:`HillParameters`
    fields (unknown keys raise :class:`OptionError` naming the field and the valid keys); or an instance."""
    if value is None or value is False:
        return None
    if value is True:
        return HillParameters()
    if isinstance(value, HillParameters):
        return value
    if isinstance(value, str) and value.lower() in ("true", "false", "on", "off", "thelen2003"):
        return None if value.lower() in ("false", "off") else HillParameters()
    if not isinstance(value, Mapping):
        raise OptionError(field, f"must be true/false or a mapping of {', '.join(_FIELDS)}; got {type(value).__name__}")
    unknown = sorted(set(value) - set(_FIELDS))
    if unknown:
        raise OptionError(f"{field}.{unknown[0]}", "unknown physiology parameter", choices=_FIELDS)
    kw: dict[str, Any] = {}
    if "family" in value:
        if value["family"] not in FAMILIES:
            raise OptionError(f"{field}.family", f"unknown curve family {value['family']!r}", choices=tuple(FAMILIES))
        kw["family"] = value["family"]
    for key in ("active", "passive"):
        if key in value:
            if not isinstance(value[key], bool):
                raise OptionError(f"{field}.{key}", f"must be true or false, got {value[key]!r}")
            kw[key] = value[key]
    for key in ("active_width", "passive_shape", "passive_strain"):
        if key in value:
            v = value[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise OptionError(f"{field}.{key}", f"must be a finite number > 0 (dimensionless), got {v!r}")
            kw[key] = float(v)
    if "tonic_activation" in value:
        kw["tonic_activation"] = parse_tonic(value["tonic_activation"], f"{field}.tonic_activation")
    return HillParameters(**kw)


def parse_tonic(v: Any, field: str = "physiology.tonic_activation") -> float:
    """A tonic activation floor: a number in [0, 1) (fraction of full activation) or a preset name."""
    if isinstance(v, str):
        if v not in TONIC_PRESETS:
            raise OptionError(field, f"unknown tonic activation preset {v!r}", choices=tuple(TONIC_PRESETS))
        return TONIC_PRESETS[v][0]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not 0.0 <= v < 1.0:
        raise OptionError(field, f"must be a number in [0, 1) (fraction of full activation) or one of "
                                 f"{', '.join(TONIC_PRESETS)}, got {v!r}")
    return float(v)


def rest_lengths(model: EyeModel) -> np.ndarray:
    """Rest path lengths (n,) mm: the model's ``rest_length_mm`` or its path lengths in primary position."""
    if model.rest_length is not None:
        return np.asarray(model.rest_length, dtype=float)
    return model.paths_at(np.eye(3)[None]).length[0]


@dataclass(frozen=True, eq=False)
class MuscleState:
    """Muscle quantities at N orientations; per-muscle arrays (N, n) in :attr:`EyeModel.muscles` order.

    ``length`` path length (mm); ``length_change`` length − rest (mm); ``fiber_length_norm`` l̃;
    ``musculotendon_length`` L_MT (mm); ``active_multiplier`` f_L; ``passive_multiplier`` f_PE;
    ``passive_tension`` P (N); ``upper`` active upper bound on the LR-equivalent force F (N);
    ``passive_torque`` (N, 3) N·mm head frame; ``G`` (N, 3, n) mm (λ-scaled moment matrix).
    """

    length: np.ndarray
    length_change: np.ndarray
    fiber_length_norm: np.ndarray
    musculotendon_length: np.ndarray
    active_multiplier: np.ndarray
    passive_multiplier: np.ndarray
    passive_tension: np.ndarray
    upper: np.ndarray
    passive_torque: np.ndarray
    G: np.ndarray


#: Plausible optimal fibre lengths, mm. The UPAT model has 39.6–49.0 mm (Filip et al. 2018, the bundled
#: values); human rectus bellies are about 40 mm long. Below 10 mm a few degrees of gaze stretch a fibre by
#: tens of percent, far beyond the range the Thelen 2003 curves were fitted on (passive tensions of 1e37 N
#: came back from 0.1 mm fibres); above 100 mm no extraocular muscle fits in an orbit.
FIBER_LENGTH_RANGE_MM = (10.0, 100.0)
#: Plausible tendon slack lengths, mm: UPAT has 1.5 (IO) to 26.5 (SO, whose reflected tendon is long).
TENDON_SLACK_RANGE_MM = (0.0, 60.0)
#: Normalised fibre lengths l̃ over which the Thelen 2003 force–length curves describe muscle: outside it a
#: state is flagged (:func:`physiology_flags`), not hidden.
FIBER_LENGTH_NORM_RANGE = (0.5, 1.6)


def _require(model: EyeModel) -> tuple[np.ndarray, np.ndarray]:
    """(optimal fibre lengths, tendon slack lengths) (n,) mm, checked against their plausible ranges."""
    if model.optimal_fiber_length is None:
        raise ModelError(
            f"muscles.{model.muscles[0]}.optimal_fiber_length_mm",
            "the physiology option needs optimal fibre lengths (mm) for every muscle in the model",
        )
    lopt = np.asarray(model.optimal_fiber_length, dtype=float)
    lts = np.asarray(model.tendon_slack_length if model.tendon_slack_length is not None else np.zeros(model.n_muscles),
                     dtype=float)
    for key, values, (lo, hi), why in (
        ("optimal_fiber_length_mm", lopt, FIBER_LENGTH_RANGE_MM, "UPAT's are 39.6–49.0 mm (Filip et al. 2018)"),
        ("tendon_slack_length_mm", lts, TENDON_SLACK_RANGE_MM, "UPAT's are 1.5–26.5 mm (Filip et al. 2018)"),
    ):
        bad = np.flatnonzero((values < lo) | (values > hi))
        if bad.size:
            i = int(bad[0])
            raise ModelError(f"muscles.{model.muscles[i]}.{key}",
                             f"is {values[i]:.4g} mm; the physiology accepts {lo:g}–{hi:g} mm ({why}), the range "
                             "in which the Thelen 2003 force–length curves describe an extraocular muscle")
    return lopt, lts


def physiology_flags(muscles: tuple[str, ...], fiber_length_norm: np.ndarray) -> list[str]:
    """One sentence per muscle whose normalised fibre length l̃ lies outside
    :data:`FIBER_LENGTH_NORM_RANGE`, where the curves are extrapolated (an output far from physiology)."""
    lo, hi = FIBER_LENGTH_NORM_RANGE
    return [f"{m}: normalised fibre length {v:.3g} is outside {lo:g}–{hi:g}, where the Thelen 2003 curves "
            "were fitted; its tensions are extrapolated"
            for m, v in zip(muscles, np.asarray(fiber_length_norm, dtype=float)) if np.isfinite(v) and not lo <= v <= hi]


def muscle_state(
    model: EyeModel, rotations: np.ndarray, params: HillParameters | None = None, rest: np.ndarray | None = None
) -> MuscleState:
    """Evaluate the physiology at rotation matrices (N, 3, 3) (globe → head, primary = identity).

    ``rest`` (n,) mm overrides :func:`rest_lengths` (callers evaluating many orientations pass it once).

    With ``params`` ``None`` the multipliers are those of Thelen 2003 defaults but nothing is switched
    off; callers decide what to use (see :class:`HillParameters` ``active``/``passive``).
    """
    p = params or HillParameters()
    lopt, lts = _require(model)
    rot = np.asarray(rotations, dtype=float)
    G = model.moment_matrix_at(rot)
    length = model.paths_at(rot).length
    rest = rest_lengths(model) if rest is None else np.asarray(rest, dtype=float)
    dl = length - rest[None, :]
    l_norm = 1.0 + dl / lopt[None, :]
    fa = active_force_length(l_norm, p.active_width)
    fp = passive_force_length(l_norm, p.passive_shape, p.passive_strain)
    fmax = np.asarray(model.max_force, dtype=float)
    passive = fmax[None, :] * fp
    upper = fmax[None, :] * fa / model.lam[None, :]
    # Tension P_i pulls like a force P_i/λ_i of the λ-scaled column: T = Σ g_i P_i/λ_i.
    t_passive = np.einsum("Nkn,Nn->Nk", G, passive / model.lam[None, :])
    return MuscleState(
        length=length,
        length_change=dl,
        fiber_length_norm=l_norm,
        musculotendon_length=lts[None, :] + lopt[None, :] + dl,
        active_multiplier=fa,
        passive_multiplier=fp,
        passive_tension=passive,
        upper=upper,
        passive_torque=t_passive,
        G=G,
    )
