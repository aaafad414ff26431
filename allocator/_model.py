"""The eye model: signed muscle geometry, strengths and globe, loaded from package data or a file."""

from __future__ import annotations

import copy
import hashlib
import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ._errors import ModelError, UnknownMuscleError
from ._gaze import gaze_rotations
from ._geometry import MusclePaths
from ._joint import EyeJoint
from ._osim import osim_model_data
from ._wraps import WRAP_GEOMETRIES, WrapGeometry, get_wrap

__all__ = ["EyeModel", "HUMAN_MUSCLES", "WRAPS", "bundled_models"]

#: The six human extraocular muscles, in the default data-file order.
HUMAN_MUSCLES = ("LR", "MR", "SR", "IR", "SO", "IO")
#: The built-in wrap-sphere choices, the names of :data:`allocator._wraps.WRAP_GEOMETRIES` at import:
#: each muscle's own virtual globe through its insertion (SEE++), the globe, or OpenSim ``WrapSphere``
#: semantics on each muscle's own sphere (``wrap_centre_mm``/``wrap_radius_mm``; the insertion may lie
#: off it; :mod:`allocator._wrap_opensim`). Validation reads the live registry, so a wrap registered
#: later (:func:`allocator._wraps.register_wrap`) is accepted and listed in the errors' choices.
WRAPS = tuple(WRAP_GEOMETRIES)
_EYES = ("right", "left")
_TOP_KEYS = {"schema", "name", "title", "eye", "frame", "units", "globe", "sources", "muscles", "muscle_set", "wrap", "joint"}
_REQUIRED_TOP = ("name", "globe", "muscles")
_MUSCLE_KEYS = {
    "name", "long_name", "origin_mm", "insertion_mm", "pulley_mm", "lambda", "max_force_N",
    "optimal_fiber_length_mm", "tendon_slack_length_mm", "rest_length_mm", "wrap_centre_mm", "wrap_radius_mm",
}
_REQUIRED_MUSCLE = ("name", "origin_mm", "insertion_mm", "lambda", "max_force_N")
_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,31}$")
_MIN_SEPARATION_MM = 1e-6


@lru_cache(maxsize=1)
def bundled_models() -> tuple[str, ...]:
    """Names of the geometry sets shipped as package data."""
    files = resources.files("allocator") / "data"
    return tuple(sorted(p.name[:-5] for p in files.iterdir() if p.name.endswith(".json") and p.name != "paper_groups.json"))


def _vec3(field: str, value: Any) -> np.ndarray:
    if isinstance(value, (str, bytes, bool)) or not isinstance(value, Sequence) or len(value) != 3:
        raise ModelError(field, "must be a list of three numbers [x, y, z] in mm")
    try:
        arr = np.array([float(v) if not isinstance(v, bool) else math.nan for v in value])
    except (TypeError, ValueError):
        raise ModelError(field, "must be a list of three numbers [x, y, z] in mm") from None
    if not np.all(np.isfinite(arr)):
        raise ModelError(field, "must be finite numbers (no NaN or infinity)")
    return arr


def _positive(field: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ModelError(field, f"must be a number, got {type(value).__name__}")
    v = float(value)
    if not math.isfinite(v) or v <= 0:
        raise ModelError(field, f"must be a finite number > 0, got {value!r}")
    return v


#: Accepted range of λ (a muscle's maximum force relative to the LR's, dimensionless). Human extraocular
#: muscles span 0.5–1.3 (docs/model-and-frame.md); the range leaves room for any model while keeping λ-scaled
#: moment arms and forces (G ∝ λ, F ∝ 1/λ) far from overflow and underflow (λ = 1e-300 or 1e308
#: made non-finite intermediates).
LAMBDA_RANGE = (1e-3, 1e3)


def _lambda(field: str, value: Any) -> float:
    v = _positive(field, value)
    lo, hi = LAMBDA_RANGE
    if not lo <= v <= hi:
        raise ModelError(field, f"must be within {lo:g} … {hi:g} (maximum force relative to the LR's), got {v:g}")
    return v


def _sources(value: Any) -> dict[str, str]:
    """The optional ``sources`` mapping (citation per quantity); absent or null → empty."""
    if value is None:
        return {}
    if not isinstance(value, Mapping) or not all(isinstance(k, str) and isinstance(v, str) for k, v in value.items()):
        raise ModelError("sources", "must be an object of strings (a citation per quantity) or null")
    return dict(value)


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class EyeModel:
    """One eye's muscle geometry and strengths.

    Frame: head-fixed, origin at the globe centre, x temporal (for the right eye), y anterior, z
    superior, right-handed, mm (docs/model-and-frame.md). A left eye (:meth:`mirrored`) keeps the same head
    axes, with every point's x negated; its torques are therefore in the same head frame (for a left
    eye +z is abduction and +y intorsion — see :meth:`anatomical_components`).

    Arrays are in :attr:`muscles` order: ``origin``, ``insertion``, ``pulley`` (n, 3) mm (``pulley``
    equals ``origin`` where the muscle has none), ``lam`` (n,) the paper's λ, ``max_force`` (n,) N.
    With ``wrap="opensim_sphere"``: ``wrap_centre`` (n, 3) mm (globe frame, primary position) and
    ``wrap_sphere_radius`` (n,) mm, each muscle's OpenSim wrap sphere. ``joint``: the OpenSim eye joint's
    coordinates (names, head-frame axes, order) when the model came from an ``.osim`` file, else None.

    λᵢ is muscle i's maximum force relative to the :attr:`reference_muscle`'s (the LR in the bundled
    models), so G is λ-scaled and activation forces F are in reference-muscle-equivalent newtons:
    :attr:`reference_max_force` is 100 % activation for every muscle, and the default upper force bound
    of every strategy (see :func:`allocator._bounds.default_upper`).
    """

    name: str
    title: str
    eye: str
    muscles: tuple[str, ...]
    long_names: tuple[str, ...]
    origin: np.ndarray
    insertion: np.ndarray
    pulley: np.ndarray
    has_pulley: tuple[bool, ...]
    lam: np.ndarray
    max_force: np.ndarray
    optimal_fiber_length: np.ndarray | None
    tendon_slack_length: np.ndarray | None
    rest_length: np.ndarray | None
    globe_mass_g: float
    globe_radius_mm: float
    wrap: str = "virtual_globe"
    muscle_set: str = "human"
    sources: Mapping[str, str] = field(default_factory=dict)
    wrap_centre: np.ndarray | None = None
    wrap_sphere_radius: np.ndarray | None = None
    joint: EyeJoint | None = None

    # ---------------------------------------------------------------- construction
    @classmethod
    def default(cls) -> EyeModel:
        """The paper's Table 2 geometry (SEE++ "Miller and Demer"), right eye, virtual-globe wrap."""
        return cls.named("miller_demer")

    @classmethod
    def named(cls, name: str, *, eye: str = "right", wrap: str | None = None) -> EyeModel:
        """A bundled geometry set by name (see :func:`bundled_models`), optionally mirrored/re-wrapped
        (``wrap=None``: the model's own wrap, ``virtual_globe`` for the SEE++ sets, ``opensim_sphere`` for
        ``upat``)."""
        names = bundled_models()
        if name not in names:
            raise ModelError("model", f"unknown model {name!r}", choices=names)
        if eye not in _EYES:
            raise ModelError("eye", f"unknown eye {eye!r}", choices=_EYES)
        if wrap is not None:
            get_wrap(wrap)
        return _bundled(name, eye, wrap)

    @classmethod
    def from_osim(cls, path: str | Path, eye: str = "right", *, muscle_names: Mapping[str, str] | None = None,
                  wrap: str = "opensim_sphere") -> EyeModel:
        """Read an OpenSim 3.x or 4.x model file (see :func:`allocator.opensim.read_osim`): the six muscles
        of ``eye`` (UPAT names such as ``r_Lateral_Rectus`` by default; ``muscle_names`` maps our names
        ``LR, MR, SR, IR, SO, IO`` to the file's), in the head frame of docs/model-and-frame.md, mm."""
        get_wrap(wrap)  # before reading the file: the cheaper error first
        return cls.from_dict(osim_model_data(path, eye, muscle_names=muscle_names, wrap=wrap))

    @classmethod
    def from_file(cls, path: str | Path) -> EyeModel:
        """Load a model file (JSON, the schema of the bundled ``allocator/data/*.json``)."""
        p = Path(path)
        try:
            data = json.loads(p.read_text())
        except FileNotFoundError:
            raise ModelError("path", f"no such file: {p}") from None
        except json.JSONDecodeError as exc:
            raise ModelError("path", f"{p} is not valid JSON ({exc})") from None
        return cls.from_dict(data)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> EyeModel:
        """Validate a model mapping and build the model. Raises :class:`ModelError` naming the field."""
        if not isinstance(data, Mapping):
            raise ModelError("model", "must be a JSON object")
        extra = sorted(set(data) - _TOP_KEYS)
        if extra:
            raise ModelError(extra[0], "unknown top-level field", choices=sorted(_TOP_KEYS))
        for k in _REQUIRED_TOP:
            if k not in data:
                raise ModelError(k, "is required")
        name = data["name"]
        if not isinstance(name, str) or not name:
            raise ModelError("name", "must be a non-empty string")
        eye = data.get("eye", "right")
        if eye not in _EYES:
            raise ModelError("eye", f"unknown eye {eye!r}", choices=_EYES)
        wrap = data.get("wrap", "virtual_globe")
        geometry = get_wrap(wrap)
        muscle_set = data.get("muscle_set", "human")
        if muscle_set not in ("human", "custom"):
            raise ModelError("muscle_set", f"unknown muscle set {muscle_set!r}", choices=("human", "custom"))
        globe = data["globe"]
        if not isinstance(globe, Mapping) or set(globe) != {"mass_g", "radius_mm"}:
            raise ModelError("globe", "must be an object with exactly mass_g and radius_mm")
        mass = _positive("globe.mass_g", globe["mass_g"])
        radius = _positive("globe.radius_mm", globe["radius_mm"])
        muscles = data["muscles"]
        if not isinstance(muscles, Sequence) or isinstance(muscles, (str, bytes)) or not muscles:
            raise ModelError("muscles", "must be a non-empty list of muscle objects")

        names: list[str] = []
        rows: list[dict[str, Any]] = []
        for k, m in enumerate(muscles):
            where = f"muscles[{k}]"
            if not isinstance(m, Mapping):
                raise ModelError(where, "must be an object")
            mname = m.get("name")
            if not isinstance(mname, str) or not _NAME_RE.match(mname):
                raise ModelError(f"{where}.name", "must be a short identifier such as 'LR'")
            where = f"muscles.{mname}"
            if mname in names:
                raise ModelError(where, "appears twice")
            extra = sorted(set(m) - _MUSCLE_KEYS)
            if extra:
                raise ModelError(f"{where}.{extra[0]}", "unknown field", choices=sorted(_MUSCLE_KEYS))
            for req in _REQUIRED_MUSCLE:
                if req not in m:
                    raise ModelError(f"{where}.{req}", "is required")
            names.append(mname)
            row: dict[str, Any] = {
                "long_name": str(m.get("long_name", mname)),
                "origin": _vec3(f"{where}.origin_mm", m["origin_mm"]),
                "insertion": _vec3(f"{where}.insertion_mm", m["insertion_mm"]),
                "lam": _lambda(f"{where}.lambda", m["lambda"]),
                "max_force": _positive(f"{where}.max_force_N", m["max_force_N"]),
            }
            pul = m.get("pulley_mm")
            row["has_pulley"] = pul is not None
            row["pulley"] = row["origin"] if pul is None else _vec3(f"{where}.pulley_mm", pul)
            for key in ("optimal_fiber_length_mm", "tendon_slack_length_mm", "rest_length_mm", "wrap_radius_mm"):
                row[key] = _positive(f"{where}.{key}", m[key]) if key in m else None
            row["wrap_centre_mm"] = _vec3(f"{where}.wrap_centre_mm", m["wrap_centre_mm"]) if "wrap_centre_mm" in m else None
            for key in geometry.required_muscle_keys:
                if m.get(key) is None:
                    raise ModelError(f"{where}.{key}", f"is required with wrap {wrap!r}")
            _check_points(where, row, radius, geometry)
            rows.append(row)

        if muscle_set == "human":
            missing = [h for h in HUMAN_MUSCLES if h not in names]
            extra = [x for x in names if x not in HUMAN_MUSCLES]
            if missing:
                raise ModelError(f"muscles.{missing[0]}", f"missing muscle(s) {missing}", choices=HUMAN_MUSCLES)
            if extra:
                raise ModelError(
                    f"muscles.{extra[0]}",
                    "is not a human extraocular muscle (set muscle_set to 'custom' for other actuator sets)",
                    choices=HUMAN_MUSCLES,
                )
        elif len(names) < 3:
            raise ModelError("muscles", "a custom model needs at least three muscles to span three torque axes")

        def opt(key: str) -> np.ndarray | None:
            vals = [r[key] for r in rows]
            if all(v is None for v in vals):
                return None
            if any(v is None for v in vals):
                miss = names[[v is None for v in vals].index(True)]
                raise ModelError(f"muscles.{miss}.{key}", "given for some muscles but not this one")
            return _ro(vals)

        joint = None
        if data.get("joint") is not None:
            joint = EyeJoint.from_dict(data["joint"])
        return cls(
            name=name,
            title=str(data.get("title", name)),
            eye=eye,
            muscles=tuple(names),
            long_names=tuple(r["long_name"] for r in rows),
            origin=_ro([r["origin"] for r in rows]),
            insertion=_ro([r["insertion"] for r in rows]),
            pulley=_ro([r["pulley"] for r in rows]),
            has_pulley=tuple(r["has_pulley"] for r in rows),
            lam=_ro([r["lam"] for r in rows]),
            max_force=_ro([r["max_force"] for r in rows]),
            optimal_fiber_length=opt("optimal_fiber_length_mm"),
            tendon_slack_length=opt("tendon_slack_length_mm"),
            rest_length=opt("rest_length_mm"),
            globe_mass_g=mass,
            globe_radius_mm=radius,
            wrap=wrap,
            muscle_set=muscle_set,
            sources=_sources(data.get("sources")),
            wrap_centre=opt("wrap_centre_mm"),
            wrap_sphere_radius=opt("wrap_radius_mm"),
            joint=joint,
        )

    def to_dict(self) -> dict[str, Any]:
        """The model in the file schema (round-trips through :meth:`from_dict`)."""
        muscles = []
        for i, n in enumerate(self.muscles):
            m: dict[str, Any] = {
                "name": n,
                "long_name": self.long_names[i],
                "origin_mm": self.origin[i].tolist(),
                "insertion_mm": self.insertion[i].tolist(),
                "pulley_mm": self.pulley[i].tolist() if self.has_pulley[i] else None,
                "lambda": float(self.lam[i]),
                "max_force_N": float(self.max_force[i]),
            }
            for key, arr in (
                ("optimal_fiber_length_mm", self.optimal_fiber_length),
                ("tendon_slack_length_mm", self.tendon_slack_length),
                ("rest_length_mm", self.rest_length),
                ("wrap_radius_mm", self.wrap_sphere_radius),
            ):
                if arr is not None:
                    m[key] = float(arr[i])
            if self.wrap_centre is not None:
                m["wrap_centre_mm"] = self.wrap_centre[i].tolist()
            muscles.append(m)
        return {
            "schema": "eye-muscle-allocator/eye-model/1",
            "name": self.name,
            "title": self.title,
            "eye": self.eye,
            "wrap": self.wrap,
            "muscle_set": self.muscle_set,
            "globe": {"mass_g": self.globe_mass_g, "radius_mm": self.globe_radius_mm},
            "sources": dict(self.sources),
            "muscles": muscles,
            **({"joint": self.joint.to_dict()} if self.joint is not None else {}),
        }

    # ---------------------------------------------------------------- variants
    def mirrored(self) -> EyeModel:
        """The other eye: every point's x negated (docs/model-and-frame.md); same head axes."""
        d = self.to_dict()
        for m in d["muscles"]:
            for key in ("origin_mm", "insertion_mm", "pulley_mm", "wrap_centre_mm"):
                if m.get(key) is not None:
                    m[key][0] = -m[key][0]
        # The joint's coordinates belong to this eye's joint in the file, not to its mirror image.
        d.pop("joint", None)
        d["eye"] = "left" if self.eye == "right" else "right"
        return EyeModel.from_dict(d)

    def with_wrap(self, wrap: str) -> EyeModel:
        """The same model with another wrap sphere (a name of :data:`allocator._wraps.WRAP_GEOMETRIES`)."""
        get_wrap(wrap)
        d = copy.deepcopy(self.to_dict())
        d["wrap"] = wrap
        return EyeModel.from_dict(d)

    # ---------------------------------------------------------------- properties
    @property
    def n_muscles(self) -> int:
        return len(self.muscles)

    @property
    def wrap_geometry(self) -> type[WrapGeometry]:
        """The registered class of :attr:`wrap` (:mod:`allocator._wraps`): its sphere, paths and G."""
        return get_wrap(self.wrap)

    @property
    def wrap_radius(self) -> np.ndarray:
        """Radius (n,) of each muscle's wrap sphere, mm (:meth:`WrapGeometry.sphere` of :attr:`wrap`)."""
        return self.wrap_geometry.sphere(self.insertion, self.globe_radius_mm, self.wrap_centre,
                                         self.wrap_sphere_radius)[1]

    @property
    def wrap_insertion(self) -> np.ndarray:
        """Insertions (n, 3) the paths use, mm (:meth:`WrapGeometry.path_insertion`: on their wrap spheres,
        projected radially onto the globe for ``wrap='globe'``)."""
        return self.wrap_geometry.path_insertion(self.insertion, self.globe_radius_mm)

    @property
    def inertia_kg_mm2(self) -> float:
        """Moment of inertia of a uniform solid sphere, (2/5) M R², in kg·mm²."""
        return 0.4 * self.globe_mass_g * 1e-3 * self.globe_radius_mm**2

    @property
    def content_hash(self) -> str:
        """SHA-256 of the canonical JSON of :meth:`to_dict` (identifies the numbers, not the file)."""
        blob = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":")).encode()
        return hashlib.sha256(blob).hexdigest()

    @property
    def reference_muscle(self) -> str:
        """The muscle whose maximum force is the unit of λ: the first with λ = 1 (the LR in the bundled
        models, docs/model-and-frame.md); the first muscle if no λ is 1 (a custom model with another scale)."""
        ones = np.flatnonzero(np.abs(self.lam - 1.0) <= 1e-12)
        return self.muscles[int(ones[0]) if ones.size else 0]

    @property
    def reference_max_force(self) -> float:
        """The reference muscle's maximum force over its λ, N: F_max,ref / λ_ref (= F_max,ref, as λ_ref is 1
        unless no muscle has λ = 1). With G λ-scaled, an activation force F of this size is 100 %
        activation for every muscle (tension λᵢF = F_max,i); it is the default upper force bound. From
        the model data (``max_force_N`` and ``lambda``): 1.471 N, the LR's, for the bundled models."""
        k = self.muscles.index(self.reference_muscle)
        return float(self.max_force[k] / self.lam[k])

    def index(self, muscle: str, field: str = "muscle") -> int:
        """Position of a muscle name in :attr:`muscles`; :class:`UnknownMuscleError` otherwise."""
        try:
            return self.muscles.index(muscle)
        except ValueError:
            raise UnknownMuscleError(field, f"unknown muscle {muscle!r}", choices=self.muscles) from None

    # ---------------------------------------------------------------- mechanics
    def paths(self, gaze: Any = None) -> MusclePaths:
        """Muscle paths (:class:`MusclePaths`, arrays with a leading gaze axis) at one gaze or many."""
        rot, _ = gaze_rotations(gaze, self.eye)
        return self.paths_at(rot)

    def paths_at(self, rotations: np.ndarray) -> MusclePaths:
        """Muscle paths for globe rotation matrices (N, 3, 3): :meth:`WrapGeometry.paths` of :attr:`wrap`."""
        return self.wrap_geometry.paths(self, rotations)

    def moment_matrix(self, gaze: Any = None) -> np.ndarray:
        """G(gaze): shape (3, n) for one gaze, (N, 3, n) for a sequence/array of N gazes.

        Column i is ``λ_i`` × the moment about the globe centre of a 1 N pull of muscle i, in mm, so
        ``G @ F`` is the torque in N·mm (head frame) for activation forces F in N. The wrap sphere is
        :attr:`wrap` (default: each muscle's virtual globe through its insertion, as SEE++).
        """
        rot, batched = gaze_rotations(gaze, self.eye)
        g = self.moment_matrix_at(rot)
        return g if batched else g[0]

    def moment_matrix_at(self, rotations: np.ndarray) -> np.ndarray:
        """G for rotation matrices (N, 3, 3) → (N, 3, n): :meth:`WrapGeometry.moment_matrix` of :attr:`wrap`."""
        return self.wrap_geometry.moment_matrix(self, rotations)

    def path_lengths(self, gaze: Any = None) -> np.ndarray:
        """Path lengths origin → pulley → tangent point → arc → insertion, mm: (n,) or (N, n)."""
        rot, batched = gaze_rotations(gaze, self.eye)
        length = self.paths_at(rot).length
        return length if batched else length[0]

    def anatomical_components(self, torque: Any) -> dict[str, np.ndarray]:
        """Name head-frame torque components anatomically for this eye.

        Returns ``elevation`` (x), ``extorsion`` and ``adduction``: for a right eye these are +x, +y,
        +z; for a left eye +x, −y, −z (the mirror flips the sense of rotations about y and z).
        """
        t = np.asarray(torque, dtype=float)
        s = 1.0 if self.eye == "right" else -1.0
        return {"elevation": t[..., 0], "extorsion": s * t[..., 1], "adduction": s * t[..., 2]}

    def __repr__(self) -> str:
        return f"EyeModel(name={self.name!r}, eye={self.eye!r}, wrap={self.wrap!r}, muscles={self.muscles})"


@lru_cache(maxsize=32)
def _bundled(name: str, eye: str, wrap: str) -> EyeModel:
    """Bundled models are immutable (frozen, read-only arrays), so one instance per variant serves all."""
    text = (resources.files("allocator") / "data" / f"{name}.json").read_text()
    m = EyeModel.from_dict(json.loads(text))
    m = m if wrap is None or wrap == m.wrap else m.with_wrap(wrap)
    return m.mirrored() if eye != m.eye else m


def _check_points(where: str, row: dict[str, Any], radius: float, geometry: type[WrapGeometry]) -> None:
    o, i, p = row["origin"], row["insertion"], row["pulley"]
    ilen = float(np.linalg.norm(i))
    if ilen < radius - 0.01:
        raise ModelError(f"{where}.insertion_mm", f"lies inside the globe (|I| = {ilen:.3f} mm < radius {radius} mm)")
    centre, r = geometry.sphere(i, radius, row["wrap_centre_mm"], row["wrap_radius_mm"])
    centre, r_wrap = np.asarray(centre, dtype=float), float(r)
    for key, pt in (("pulley_mm" if row["has_pulley"] else "origin_mm", p), ("origin_mm", o)):
        dist = float(np.linalg.norm(pt - centre))
        if dist <= r_wrap:
            raise ModelError(
                f"{where}.{key}",
                f"lies inside the globe/wrap sphere (distance {dist:.3f} mm ≤ wrap radius {r_wrap:.3f} mm)",
            )
    if row["has_pulley"] and np.linalg.norm(p - o) < _MIN_SEPARATION_MM:
        raise ModelError(f"{where}.pulley_mm", "coincides with the origin (zero-length segment); use null for no pulley")
    if np.linalg.norm(p - i) < _MIN_SEPARATION_MM:
        raise ModelError(f"{where}.{'pulley_mm' if row['has_pulley'] else 'origin_mm'}", "coincides with the insertion")
    if np.linalg.norm(np.cross(i, p)) < 1e-9 * max(1.0, ilen * float(np.linalg.norm(p))):
        raise ModelError(f"{where}.insertion_mm", "the centre, insertion and pulley are collinear: no moment arm")
