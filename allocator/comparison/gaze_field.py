"""Fields of gaze: one allocation per gaze of a horizontal × vertical grid, as the maps that SEE++ and
Orbit draw (units: degrees, N, N·mm; head frame of docs/model-and-frame.md).

At each gaze (h, v) of the grid (Fick degrees, + adduction / + elevation, Listing's-law torsion) the
torque to allocate is either a given torque T (N·mm, head frame; the same at every gaze) or, by default,
the **hold torque** kφ that keeps the globe still against the orbital tissue's elastic torque −kφ
(φ the rotation vector of the gaze from primary position, k the tissue stiffness of
:mod:`allocator.dynamics.tissue`; the same torque as :func:`allocator.hold` with ``physiology=False``).
The whole grid is one :func:`allocator.allocate_batch` call (a gaze per row) and one
:func:`allocator.comparison.attainable_margins` call, so a 41 × 41 grid takes well under a second.

The field holds per gaze: each muscle's tension (N), the total force Σ tensions (N), the active count,
the attainability margin (N·mm: > 0 inside the attainable set {G F : l ≤ F ≤ u} at that gaze, < 0 its
distance outside), the status and the residual norm (N·mm). Arrays are indexed [vertical, horizontal].
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._api import allocate_batch, resolve_model
from .._errors import GazeError, OptionError
from .._gaze import MAX_FICK_DEG, gaze_rotations
from .._limits import GAZE_LIMIT_REASON
from .._model import EyeModel
from .attainable import attainable_margins

__all__ = ["GazeField", "gaze_field", "QUANTITIES", "DEFAULT_GRID_DEG"]

#: What a field of gaze can show: one map per muscle (``tension``) or one map (the others).
QUANTITIES = ("tension", "total_force", "active_count", "margin", "status")
#: Default grid: −40° to +40° in 2° steps on both axes (41 × 41 gazes), inside the ±50° input limit.
DEFAULT_GRID_DEG = (-40.0, 40.0, 41)
#: Largest grid accepted (gazes): one allocate_batch call of this many rows stays well under a second.
MAX_GAZES = 250_000


@dataclass(frozen=True, eq=False)
class GazeField:
    """An allocation at every gaze of a grid. ``horizontal_deg`` (nh,), ``vertical_deg`` (nv,) Fick degrees;
    ``tensions`` (nv, nh, n) N; ``total_force``, ``margin`` (N·mm), ``residual_norm`` (N·mm) (nv, nh);
    ``active_count`` (nv, nh) int; ``status`` (nv, nh) str; ``torque`` (nv, nh, 3) N·mm, the torque
    allocated at each gaze (the hold torque kφ in ``mode == "hold"``)."""

    horizontal_deg: np.ndarray
    vertical_deg: np.ndarray
    muscles: tuple[str, ...]
    tensions: np.ndarray
    total_force: np.ndarray
    active_count: np.ndarray
    margin: np.ndarray
    status: np.ndarray
    residual_norm: np.ndarray
    torque: np.ndarray
    mode: str
    strategy: str
    model: str
    eye: str
    options: dict[str, Any] = field(default_factory=dict)
    tissue: dict[str, Any] | None = None

    @property
    def shape(self) -> tuple[int, int]:
        return (self.vertical_deg.size, self.horizontal_deg.size)

    def status_counts(self) -> dict[str, int]:
        values, counts = np.unique(self.status, return_counts=True)
        return {str(v): int(c) for v, c in zip(values, counts)}

    def columns(self) -> dict[str, np.ndarray]:
        """One row per gaze (vertical-major), for Parquet/CSV: gaze, torque, each muscle's tension, the rest."""
        H, V = np.meshgrid(self.horizontal_deg, self.vertical_deg)
        out: dict[str, np.ndarray] = {"gaze_horizontal_deg": H.ravel(), "gaze_vertical_deg": V.ravel()}
        for k, axis in enumerate("xyz"):
            out[f"torque_{axis}"] = self.torque[..., k].ravel()
        for i, m in enumerate(self.muscles):
            out[f"tension_{m}"] = self.tensions[..., i].ravel()
        out["total_force"] = self.total_force.ravel()
        out["active_count"] = self.active_count.ravel()
        out["margin"] = self.margin.ravel()
        out["residual_norm"] = self.residual_norm.ravel()
        out["status"] = self.status.ravel()
        return out

    def column_units(self) -> dict[str, str]:
        units = {"gaze_horizontal_deg": "deg", "gaze_vertical_deg": "deg", "torque_x": "N·mm", "torque_y": "N·mm",
                 "torque_z": "N·mm", "total_force": "N", "active_count": "", "margin": "N·mm",
                 "residual_norm": "N·mm", "status": ""}
        units.update({f"tension_{m}": "N" for m in self.muscles})
        return units

    def __repr__(self) -> str:
        what = "hold torque kφ" if self.mode == "hold" else f"torque {self.torque[0, 0].tolist()} N·mm"
        return (f"GazeField({self.shape[0]}×{self.shape[1]} gazes, h {self.horizontal_deg[0]:g}…"
                f"{self.horizontal_deg[-1]:g}°, v {self.vertical_deg[0]:g}…{self.vertical_deg[-1]:g}°; {what}; "
                f"{self.strategy} on {self.model} ({self.eye} eye); statuses {self.status_counts()})")


def _axis(name: str, value: Any) -> np.ndarray:
    if value is None:
        lo, hi, n = DEFAULT_GRID_DEG
        return np.linspace(lo, hi, n)
    a = np.asarray(value, dtype=float).reshape(-1)
    if a.size == 0 or not np.all(np.isfinite(a)):
        raise GazeError(name, "must be one or more finite angles in degrees")
    if np.any(np.abs(a) > MAX_FICK_DEG):
        raise GazeError(name, f"must lie within ±{MAX_FICK_DEG:g} degrees ({GAZE_LIMIT_REASON})")
    if a.size > 1 and np.any(np.diff(a) <= 0):
        raise GazeError(name, "must increase strictly")
    return a


def gaze_field(
    torque: Any = None,
    *,
    strategy: str = "nonnegative_qp",
    model: EyeModel | str | None = None,
    eye: str | None = None,
    horizontal_deg: Any = None,
    vertical_deg: Any = None,
    tissue: Any = True,
    **options: Any,
) -> GazeField:
    """Allocate at every gaze of the grid ``horizontal_deg`` × ``vertical_deg`` (Fick degrees; default
    −40…40° in 2° steps, :data:`DEFAULT_GRID_DEG`).

    ``torque`` [x, y, z] N·mm (head frame): the same torque at every gaze; ``None`` (default): the hold
    torque kφ against the tissue's elastic torque at each gaze (``tissue``: ``True`` for the UPAT
    coefficients, a preset name or a mapping, as :func:`allocator.hold`). ``strategy`` and ``options``
    as :func:`allocator.allocate_batch`; the margin uses the strategy's ``lower``/``upper`` options when
    it has them, else the model's default bounds."""
    from ..dynamics.tissue import elastic_torque, parse_tissue

    m = resolve_model(model, eye)
    h = _axis("horizontal_deg", horizontal_deg)
    v = _axis("vertical_deg", vertical_deg)
    if h.size * v.size > MAX_GAZES:
        raise GazeError("horizontal_deg", f"a grid of {h.size} × {v.size} gazes is more than {MAX_GAZES}")
    H, V = np.meshgrid(h, v)
    gazes = np.column_stack([H.ravel(), V.ravel()])
    N = gazes.shape[0]
    tparams = None
    if torque is None:
        tparams = parse_tissue(tissue, m.globe_radius_mm)
        if tparams is None:
            raise OptionError("tissue", "a hold map needs the tissue's elastic torque: give tissue, or a torque")
        rotations, _ = gaze_rotations(gazes, m.eye)
        torques = -elastic_torque(tparams, rotations)  # kφ: what allocator.hold allocates with physiology off
        mode = "hold"
    else:
        t = np.asarray(torque, dtype=float).reshape(-1)
        if t.shape != (3,) or not np.all(np.isfinite(t)):
            raise OptionError("torque", "must be three finite numbers [x, y, z] in N·mm")
        torques = np.broadcast_to(t, (N, 3)).copy()
        mode = "torque"
    r = allocate_batch(torques, strategy=strategy, model=m, gazes=gazes, **options)
    bounds = {k: options[k] for k in ("lower", "upper") if k in options and _is_force_option(r.strategy, k)}
    margin, _ = attainable_margins(torques, model=m, gazes=gazes, **bounds)
    shape = (v.size, h.size)
    return GazeField(
        horizontal_deg=h, vertical_deg=v, muscles=tuple(r.muscles),
        tensions=r.tensions.reshape(*shape, -1), total_force=r.tensions.sum(axis=1).reshape(shape),
        active_count=r.active.sum(axis=1).reshape(shape), margin=margin.reshape(shape),
        status=np.asarray(r.status).reshape(shape), residual_norm=r.residual_norm.reshape(shape),
        torque=torques.reshape(*shape, 3), mode=mode, strategy=r.strategy, model=r.model, eye=r.eye,
        options=dict(r.options), tissue=None if tparams is None else tparams.to_dict(),
    )


def _is_force_option(strategy: str, name: str) -> bool:
    """Whether the strategy's option ``name`` is a force bound in N (recruitment's ``lower`` is an activation)."""
    from ..formulations import get_strategy

    return any(s.name == name and s.unit == "N" for s in get_strategy(strategy).options_spec)
