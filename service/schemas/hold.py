"""POST /v1/hold: the tensions that hold a gaze against passive tissue and passive muscle forces.

Same conventions as POST /v1/allocate (strategy union, ``options`` checked against the strategy,
``model``, ``eye``); instead of a torque the request gives a ``gaze``, and ``physiology`` / ``tissue``
switch the passive loads (both on by default). The net hold torque is kφ (tissue stiffness k, φ the
gaze's rotation vector from primary position); with physiology on the strategy allocates the active part
kφ − T_passive under length-scaled upper bounds (Thelen 2003 force–length curves).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, Field, StrictBool

from allocator.dynamics.physiology import TONIC_PRESETS

from .allocate import AllocationResponse, Status, TargetFields
from .common import TORQUE_FRAME, Gaze, RequestModel, ResponseModel, Vector3, finite, tagged_union

__all__ = ["HoldFields", "HoldResponse", "PhysiologyOptions", "TissueOptions", "PhysiologyUsed", "TissueUsed"]


def _tonic_preset(v: Any) -> Any:
    # A preset's name (e.g. "collins1975") stands for its value; the field stays one number, so an error
    # names ``physiology.tonic_activation`` and nothing of the union behind it.
    return TONIC_PRESETS[v][0] if isinstance(v, str) and v in TONIC_PRESETS else v


class PhysiologyOptions(RequestModel):
    """Hill-type muscle physiology (Thelen 2003, J. Biomech. Eng. 125:70–77; OpenSim defaults); dimensionless."""

    family: Literal["thelen2003"] = Field("thelen2003", description="Force–length curve family.")
    active: StrictBool = Field(True, description="Scale each upper bound by the active force–length multiplier f_L.")
    passive: StrictBool = Field(True, description="Add the passive tensions' torque to the balance.")
    active_width: finite(ge=0.05, le=5.0) = Field(0.45, description="γ of f_L = exp(−(l̃−1)²/γ), dimensionless, 0.05…5.")
    passive_shape: finite(ge=0.5, le=10.0) = Field(5.0, description="k_PE of the passive curve, dimensionless, 0.5…10.")
    passive_strain: finite(ge=0.1, le=2.0) = Field(
        0.6, description="ε₀: fibre strain (dimensionless) at which the passive force equals the maximum isometric force, 0.1…2."
    )
    tonic_activation: Annotated[finite(ge=0.0, lt=1.0), BeforeValidator(_tonic_preset)] = Field(  # type: ignore[valid-type]
        0.0, description="Tonic activation floor a_t, a fraction of full activation, dimensionless, 0 ≤ a_t < 1 "
        "(default 0: off): every muscle's active tension is at least a_t·F_max·f_L. \"collins1975\" = 0.05, "
        "Collins, O'Meara & Scott, J. Physiol. 245:351 (1975).")


class TissueOptions(RequestModel):
    """Passive orbital tissue stiffness (a static hold has no velocity, so viscosity does not enter)."""

    preset: Literal["upat", "collins1981"] = Field(
        "upat", description="upat: 2.225 N·mm/rad (UPAT OpenSim eye model); collins1981: 1.0 gf/deg at the globe radius."
    )
    elastic_n_mm_per_rad: finite(ge=0.0, le=100.0) | None = Field(
        None, description="Stiffness k, N·mm/rad, overriding the preset; 0…100."
    )


def _switch_form(v: Any) -> str | None:
    if isinstance(v, bool):
        return "switch_bool"
    if isinstance(v, str):
        return "switch_preset"
    if isinstance(v, (dict, PhysiologyOptions, TissueOptions)):
        return "switch_object"
    return None


Physiology = Annotated[
    tagged_union("physiology", {"switch_bool": StrictBool, "switch_object": PhysiologyOptions}, _switch_form,
                 "must be true, false or an object of Thelen 2003 parameters"),
    Field(description="true (Thelen 2003 defaults), false, or an object of parameters."),
]
Tissue = Annotated[
    tagged_union("tissue", {"switch_bool": StrictBool, "switch_preset": Literal["upat", "collins1981"],
                            "switch_object": TissueOptions}, _switch_form,
                 "must be true, false, 'upat', 'collins1981' or an object {preset, elastic_n_mm_per_rad}"),
    Field(description="true (upat), false, a preset name, or an object {preset, elastic_n_mm_per_rad}."),
]


class HoldFields(TargetFields):
    """The fields of a hold request besides ``strategy`` and ``options`` (see :mod:`service.schemas.requests`)."""

    gaze: Gaze
    physiology: Physiology = True
    tissue: Tissue = True


class PhysiologyUsed(ResponseModel):
    """The physiology parameters a hold used (Thelen 2003; every number dimensionless)."""

    family: Literal["thelen2003"] = Field(description="Force–length curve family.")
    active: bool = Field(description="Upper bounds scaled by the active force–length multiplier f_L.")
    passive: bool = Field(description="Passive tensions' torque added to the balance.")
    active_width: float = Field(description="γ of f_L = exp(−(l̃−1)²/γ), dimensionless.")
    passive_shape: float = Field(description="k_PE of the passive curve, dimensionless.")
    passive_strain: float = Field(description="ε₀ of the passive curve, dimensionless.")
    tonic_activation: float | None = Field(
        None, description="Tonic activation floor a_t, dimensionless fraction of full activation; absent: 0 (off).")
    tonic_source: str | None = Field(None, description="Where tonic_activation comes from (a preset's reference, "
                                     "or \"user value\"); absent with the floor off.")
    source: str = Field(description="Reference of the curves.")


class TissueUsed(ResponseModel):
    """The orbital tissue parameters a hold used."""

    elastic_n_mm_per_rad: float = Field(description="Elastic stiffness k, N·mm/rad.")
    viscous_n_mm_s_per_rad: float = Field(description="Viscosity c, N·mm·s/rad (not used by a static hold).")
    source: str = Field(description="Reference of the numbers.")


ByMuscle = dict[str, float]
ByMuscleOrNull = dict[str, float | None]


class HoldResponse(ResponseModel):
    """Tensions holding a gaze; per-muscle quantities keyed by muscle name."""

    muscles: list[str] = Field(description="The model's muscle names, in its order.")
    gaze: Gaze | None = Field(description="The gaze, normalised.")
    rotation_vector_deg: Vector3 = Field(description="Rotation vector of the gaze from primary position, degrees, head frame.")
    torque: Vector3 = Field(description=f"Net hold torque kφ the muscles (active + passive) must produce, {TORQUE_FRAME}.")
    tissue_torque: Vector3 = Field(description=f"Orbital tissue torque −kφ it balances, {TORQUE_FRAME}.")
    passive_torque: Vector3 = Field(description=f"Torque of the passive muscle tensions, {TORQUE_FRAME}.")
    active_torque: Vector3 = Field(description=f"torque − passive_torque: what the strategy allocated, {TORQUE_FRAME}.")
    tensions: ByMuscle = Field(description="Total pull per muscle (active λF + passive), N.")
    active_tensions: ByMuscle = Field(description="Active tension λᵢFᵢ per muscle, N.")
    passive_tensions: ByMuscle = Field(description="Passive tension per muscle, N (zero with physiology off).")
    upper: ByMuscle = Field(description="Upper bound on F used, N (LR-equivalent; length-scaled with physiology).")
    length_mm: ByMuscle = Field(description="Path length per muscle, mm.")
    length_change_mm: ByMuscle = Field(description="Path length − rest length (primary position), mm.")
    fiber_length_norm: ByMuscleOrNull = Field(description="Normalised fibre length l̃, dimensionless (null with physiology off).")
    active_multiplier: ByMuscleOrNull = Field(description="f_L(l̃), dimensionless (null with physiology off).")
    passive_multiplier: ByMuscleOrNull = Field(description="f_PE(l̃), dimensionless (null with physiology off).")
    upper_source: str = Field(description="Where `upper` came from: the model's reference maximum force, options.upper, and the length scaling.")
    physiology: PhysiologyUsed | None = Field(description="Physiology parameters used; null: off.")
    physiology_flags: list[str] = Field(description="Muscles whose normalised fibre length is outside 0.5–1.6, where the "
                                        "Thelen 2003 curves were fitted (their tensions are extrapolated); empty normally.")
    tissue: TissueUsed | None = Field(description="Tissue parameters used; null: off.")
    status: Status = Field(description="Status of the allocation (see /v1/allocate).")
    residual_torque: Vector3 = Field(description=f"Net torque not produced, {TORQUE_FRAME}.")
    residual_norm: float = Field(description="Norm of residual_torque, N·mm.")
    allocation: AllocationResponse = Field(description="The strategy's allocation of active_torque.")
