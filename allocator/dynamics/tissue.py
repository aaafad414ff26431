"""Passive orbital tissue: an isotropic elastic and viscous restoring torque on the globe.

    T_tissue = −k φ − c ω          (N·mm, head frame)

φ (rad) is the rotation vector of the globe's orientation relative to primary position (axis × angle,
head frame) and ω (rad/s) the angular velocity. Coefficients (docs/model-and-frame.md):

* preset ``upat`` (default): k = 2.225 × 10⁻³ N·m/rad = 2.225 N·mm/rad, c = 2 × 10⁻³ N·m·s/rad
  = 2 N·mm·s/rad — the UPAT OpenSim eye model (Filip, Stanev, Moustakas, arXiv 1807.07332);
* preset ``collins1981``: k from Collins et al. 1981 (IOVS 20:652), about 1.0 gf/deg, converted to a
  torque with the lever arm of the globe radius r: k = 1.0 × 9.80665 × 10⁻³ N/deg × r mm × 180/π deg/rad
  (6.74 N·mm/rad for r = 11.99 mm; the lever-arm assumption is ours); c from UPAT (Collins gives none).

Robinson (1964) found the plant heavily overdamped: with the UPAT numbers and the 7.5 g, 11.99 mm globe
(I = 4.31 × 10⁻⁷ kg·m²) the time constants are I/c ≈ 0.22 ms and c/k ≈ 0.9 s.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .._errors import OptionError
from .units import N_PER_GF

__all__ = ["TissueParameters", "PRESETS", "parse_tissue", "elastic_torque", "viscous_torque"]

PRESETS = ("upat", "collins1981")
_FIELDS = ("preset", "elastic_n_mm_per_rad", "viscous_n_mm_s_per_rad")


@dataclass(frozen=True)
class TissueParameters:
    """Elastic stiffness k (N·mm/rad) and viscosity c (N·mm·s/rad) of the orbital tissue."""

    elastic_n_mm_per_rad: float = 2.225
    viscous_n_mm_s_per_rad: float = 2.0
    source: str = "UPAT OpenSim eye model (Filip et al., arXiv 1807.07332): 2.225e-3 N·m/rad, 2e-3 N·m·s/rad"

    @classmethod
    def upat(cls) -> TissueParameters:
        return cls()

    @classmethod
    def collins1981(cls, globe_radius_mm: float) -> TissueParameters:
        """Collins et al. 1981: 1.0 gf/deg, acting tangentially at the globe radius (mm)."""
        k = 1.0 * N_PER_GF * globe_radius_mm * 180.0 / math.pi
        return cls(k, 2.0, f"Collins et al. 1981 (IOVS 20:652), 1.0 gf/deg at r = {globe_radius_mm} mm; viscosity UPAT")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def parse_tissue(value: Any, globe_radius_mm: float, field: str = "tissue") -> TissueParameters | None:
    """``None``/``False`` → no tissue; ``True`` → ``upat``; a preset name; or a mapping with
    ``preset`` and/or ``elastic_n_mm_per_rad``, ``viscous_n_mm_s_per_rad`` (≥ 0) overriding it."""
    if value is None or value is False:
        return None
    if value is True:
        return TissueParameters.upat()
    if isinstance(value, TissueParameters):
        return value
    if isinstance(value, str):
        if value.lower() in ("false", "off"):
            return None
        if value.lower() in ("true", "on"):
            return TissueParameters.upat()
        return _preset(value, globe_radius_mm, field)
    if not isinstance(value, Mapping):
        raise OptionError(field, f"must be true/false, a preset name or a mapping; got {type(value).__name__}",
                          choices=PRESETS)
    unknown = sorted(set(value) - set(_FIELDS))
    if unknown:
        raise OptionError(f"{field}.{unknown[0]}", "unknown tissue parameter", choices=_FIELDS)
    base = _preset(value.get("preset", "upat"), globe_radius_mm, f"{field}.preset")
    k, c = base.elastic_n_mm_per_rad, base.viscous_n_mm_s_per_rad
    source = base.source
    for key in ("elastic_n_mm_per_rad", "viscous_n_mm_s_per_rad"):
        if key in value:
            v = value[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise OptionError(f"{field}.{key}", f"must be a finite number ≥ 0, got {v!r}")
            source = "user-given"
            if key.startswith("elastic"):
                k = float(v)
            else:
                c = float(v)
    return TissueParameters(k, c, source)


def _preset(name: Any, radius: float, field: str) -> TissueParameters:
    if name == "upat":
        return TissueParameters.upat()
    if name == "collins1981":
        return TissueParameters.collins1981(radius)
    raise OptionError(field, f"unknown tissue preset {name!r}", choices=PRESETS)


def elastic_torque(params: TissueParameters, rotations: np.ndarray) -> np.ndarray:
    """``−k φ`` (N, 3) N·mm for rotation matrices (N, 3, 3); φ the rotation vector from primary position."""
    from scipy.spatial.transform import Rotation  # here: scipy.spatial costs 0.3 s at import

    phi = Rotation.from_matrix(np.asarray(rotations, dtype=float)).as_rotvec()
    return -params.elastic_n_mm_per_rad * phi


def viscous_torque(params: TissueParameters, omega_rad_s: np.ndarray) -> np.ndarray:
    """``−c ω`` in N·mm for ω (…, 3) in rad/s (head frame)."""
    return -params.viscous_n_mm_s_per_rad * np.asarray(omega_rad_s, dtype=float)
