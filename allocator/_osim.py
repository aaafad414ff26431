"""Read an OpenSim model file (``.osim``, 3.x or 4.x XML layout) into the data of an
:class:`~allocator.EyeModel` (the schema of ``allocator/data/*.json``).

This reader sits below the model and imports nothing above it: :meth:`allocator.EyeModel.from_osim`
builds the model from :func:`osim_model_data`, and :func:`allocator.opensim.read_osim` is that method
(docs/architecture.md: imports go downwards only).

What is read, for one eye (``eye="right"`` or ``"left"``):

* the six muscles by name — UPAT's ``r_Lateral_Rectus``, ``r_Medial_Rectus``, ``r_Superior_Rectus``,
  ``r_Inferior_Rectus``, ``r_Superior_Oblique``, ``r_Inferior_Oblique`` (``l_`` for the left eye), or
  the names a ``muscle_names`` mapping gives for ``LR, MR, SR, IR, SO, IO``. Each path must be one or two
  ``PathPoint``s on ground (origin, then pulley) and a last one on the eye body (insertion), with one
  ``PathWrap`` over a ``WrapSphere`` or a ``WrapEllipsoid`` with three equal radii on the eye body
  (quadrant ``all``); anything else is a :class:`~allocator.ModelError` naming the element;
* ``max_isometric_force`` (N), ``optimal_fiber_length`` and ``tendon_slack_length`` (m → mm); λ = each
  muscle's maximum isometric force / the LR's (the paper's λ);
* the eye joint (the joint whose child is the insertions' body; ``CustomJoint`` with rotations only and
  identity ``LinearFunction``s, or ``GimbalJoint``), its centre, frames and coordinate axes;
* the body's mass (kg → g); the globe radius is the wrap-sphere radius most muscles use.

Head frame (docs/model-and-frame.md): x temporal for the right eye (the subject's right, for either eye), y
anterior, z superior, origin at the joint centre, mm. The map of OpenSim's ground axes to it is derived,
not assumed: anterior from the recti's origins to their insertions, superior from the IR to the SR
insertion, the subject's right from the MR to the LR insertion (reversed for a left eye); each is snapped
to the joint coordinate axis (±) it is closest to (within 45°), and the three must form a right-handed
frame. Points on the eye body are taken at all coordinates zero (primary position).

Elements the model holds that pip's ``opensim`` cannot load (UPAT's ``FixationController`` plugin) are
ignored with a :class:`OsimPluginWarning`; :func:`strip_plugins` writes a copy without them.
"""

from __future__ import annotations

import math
import warnings
import xml.etree.ElementTree as ET
from collections import Counter
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ._errors import ModelError
from ._joint import EyeJoint

__all__ = ["OsimPluginWarning", "UPAT_MUSCLE_NAMES", "osim_model_data", "strip_plugins", "muscle_names_for"]

#: UPAT's muscle names for the right eye (our name → the file's); ``l_`` replaces ``r_`` for the left.
UPAT_MUSCLE_NAMES = {
    "LR": "r_Lateral_Rectus", "MR": "r_Medial_Rectus", "SR": "r_Superior_Rectus",
    "IR": "r_Inferior_Rectus", "SO": "r_Superior_Oblique", "IO": "r_Inferior_Oblique",
}
_LONG = {"LR": "lateral rectus", "MR": "medial rectus", "SR": "superior rectus", "IR": "inferior rectus",
         "SO": "superior oblique", "IO": "inferior oblique"}
_ORDER = ("LR", "MR", "SR", "IR", "SO", "IO")
#: Controllers and components OpenSim itself provides; anything else in those sets is a plugin.
_BUILTIN_CONTROLLERS = {"PrescribedController", "ToyReflexController", "CorrectionController",
                        "TrackingController", "ControlSetController"}
_PLUGIN_SETS = ("ControllerSet", "ComponentSet", "components", "ProbeSet")
_BUILTIN_COMPONENTS = {"PhysicalOffsetFrame", "Marker", "Station", "ExpressionBasedCoordinateForce",
                       "CoordinateLimitForce", "JointInternalPowerProbe", "ActuatorPowerProbe",
                       "ActuatorForceProbe", "MuscleActiveFiberPowerProbe", "SystemEnergyProbe",
                       "Umberger2010MuscleMetabolicsProbe", "Bhargava2004MuscleMetabolicsProbe",
                       "Bhargava2004SmoothedMuscleMetabolics"}


class OsimPluginWarning(UserWarning):
    """An element of the model file needs a C++ plugin that pip's OpenSim lacks; it was ignored."""


def muscle_names_for(eye: str) -> dict[str, str]:
    """UPAT's default name mapping (our name → file name) for ``eye``."""
    prefix = "r_" if eye == "right" else "l_"
    return {k: prefix + v[2:] for k, v in UPAT_MUSCLE_NAMES.items()}


def _floats(el: ET.Element | None, n: int, where: str) -> np.ndarray:
    if el is None or el.text is None or not el.text.strip():
        raise ModelError(where, f"missing (expected {n} numbers)")
    try:
        vals = [float(x) for x in el.text.split()]
    except ValueError:
        raise ModelError(where, f"must be {n} numbers, got {el.text.strip()!r}") from None
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise ModelError(where, f"must be {n} finite numbers, got {el.text.strip()!r}")
    return np.array(vals)


def _text(el: ET.Element | None) -> str:
    return "" if el is None or el.text is None else el.text.strip()


def _euler_xyz(angles: np.ndarray) -> np.ndarray:
    """OpenSim's body-fixed X-Y-Z Euler angles (rad) → rotation matrix."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_euler("XYZ", angles).as_matrix()


def _frame_name(path: str) -> str:
    """``/bodyset/r_eye`` or ``r_eye`` → ``r_eye``; ``/ground`` → ``ground``."""
    return path.strip().rstrip("/").split("/")[-1]


class _Doc:
    """The parsed XML with the lookups both layouts need."""

    def __init__(self, path: Path):
        try:
            self.root = ET.parse(path).getroot()
        except FileNotFoundError:
            raise ModelError("path", f"no such file: {path}") from None
        except ET.ParseError as exc:
            raise ModelError("path", f"{path} is not valid XML ({exc})") from None
        model = self.root.find("Model") if self.root.tag == "OpenSimDocument" else None
        if model is None:
            raise ModelError("path", f"{path} is not an OpenSim model (no OpenSimDocument/Model element)")
        self.model = model
        try:
            self.version = int(self.root.get("Version", "0"))
        except ValueError:
            self.version = 0
        units = _text(model.find("length_units"))
        if units and units.lower() not in ("meters", "m"):
            raise ModelError("length_units", f"must be meters, got {units!r}", choices=("meters",))
        self.bodies = {b.get("name"): b for b in model.iter("Body")}
        for g in model.iter("Ground"):
            self.bodies.setdefault(g.get("name", "ground"), g)

    def joints(self) -> list[tuple[ET.Element, str, str]]:
        """(joint element, parent frame name, child body name) for every joint, either layout."""
        out = []
        kinds = ("CustomJoint", "GimbalJoint", "BallJoint", "PinJoint", "WeldJoint", "FreeJoint", "UniversalJoint",
                 "EllipsoidJoint", "PlanarJoint", "SliderJoint", "ScapulothoracicJoint")
        for body_name, body in self.bodies.items():  # 3.x: joints inside their child body
            jwrap = body.find("Joint")
            if jwrap is not None:
                for j in jwrap:
                    if j.tag in kinds:
                        out.append((j, _text(j.find("parent_body")), body_name))
        js = self.model.find("JointSet")  # 4.x
        if js is not None:
            for j in js.iter():
                if j.tag in kinds:
                    parent, child = self._offset(j, "parent")[0], self._offset(j, "child")[0]
                    out.append((j, parent, child))
        return out

    def _offset(self, joint: ET.Element, side: str) -> tuple[str, np.ndarray, np.ndarray]:
        """4.x: (body name, translation (m), rotation) of the joint's parent/child frame."""
        ref = _text(joint.find(f"socket_{side}_frame")) or _text(joint.find(f"socket_{side}_frame_connectee_name"))
        name = _frame_name(ref)
        frames = joint.find("frames")
        if frames is not None:
            for f in frames:
                if f.get("name") == name:
                    body = _text(f.find("socket_parent")) or _text(f.find("socket_parent_connectee_name"))
                    t = _floats(f.find("translation"), 3, f"{joint.get('name')}.frames.{name}.translation")
                    o = _floats(f.find("orientation"), 3, f"{joint.get('name')}.frames.{name}.orientation")
                    return _frame_name(body), t, _euler_xyz(o)
        return name, np.zeros(3), np.eye(3)

    def joint_frames(self, joint: ET.Element) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(t_F, R_F) of the parent frame in the parent body and (t_B, R_B) of the child frame in the child."""
        if joint.find("location_in_parent") is not None:  # 3.x
            n = joint.get("name")
            tf = _floats(joint.find("location_in_parent"), 3, f"{n}.location_in_parent")
            rf = _euler_xyz(_floats(joint.find("orientation_in_parent"), 3, f"{n}.orientation_in_parent"))
            tb = _floats(joint.find("location"), 3, f"{n}.location")
            rb = _euler_xyz(_floats(joint.find("orientation"), 3, f"{n}.orientation"))
            return tf, rf, tb, rb
        _, tf, rf = self._offset(joint, "parent")
        _, tb, rb = self._offset(joint, "child")
        return tf, rf, tb, rb

    def forces(self) -> dict[str, ET.Element]:
        fs = self.model.find("ForceSet")
        out: dict[str, ET.Element] = {}
        if fs is not None:
            objs = fs.find("objects")
            for f in (objs if objs is not None else fs):
                name = f.get("name")
                if name in out:
                    # Which of the two was meant cannot be told; OpenSim itself refuses such a model.
                    raise ModelError(f"muscles.{name}", "is defined twice in the model's ForceSet")
                if name:
                    out[name] = f
        return out

    def plugins(self) -> list[str]:
        found = []
        for set_name in _PLUGIN_SETS:
            for s in self.model.findall(set_name):
                objs = s.find("objects")
                for el in (objs if objs is not None else s):
                    if el.tag in ("objects", "groups") or el.tag in _BUILTIN_CONTROLLERS or el.tag in _BUILTIN_COMPONENTS:
                        continue
                    found.append(f"{el.tag} {el.get('name', '')!r} in {set_name}")
        return found


def strip_plugins(path: str | Path, out: str | Path) -> list[str]:
    """Write a copy of the model without the plugin elements :func:`read_osim` ignores (so that pip's
    OpenSim can load it). Returns the descriptions of what was removed."""
    doc = _Doc(Path(path))
    removed = []
    for set_name in _PLUGIN_SETS:
        for s in doc.model.findall(set_name):
            objs = s.find("objects")
            parent = objs if objs is not None else s
            for el in list(parent):
                if el.tag in ("objects", "groups") or el.tag in _BUILTIN_CONTROLLERS or el.tag in _BUILTIN_COMPONENTS:
                    continue
                parent.remove(el)
                removed.append(f"{el.tag} {el.get('name', '')!r} in {set_name}")
    ET.ElementTree(doc.root).write(out, encoding="UTF-8", xml_declaration=True)
    return removed


def _wrap_objects(body: ET.Element) -> dict[str, ET.Element]:
    ws = body.find("WrapObjectSet")
    if ws is None:
        return {}
    objs = ws.find("objects")
    return {w.get("name"): w for w in (objs if objs is not None else ws) if w.get("name")}


def _sphere(w: ET.Element, where: str) -> tuple[np.ndarray, float]:
    """(centre in the body frame (m), radius (m)) of a WrapSphere or equal-radii WrapEllipsoid."""
    name = w.get("name")
    if _text(w.find("active")).lower() == "false":
        raise ModelError(where, f"wrap object {name!r} is inactive; an eye muscle needs its wrap sphere")
    quadrant = _text(w.find("quadrant")) or "all"
    if quadrant.lower() != "all":
        raise ModelError(where, f"wrap object {name!r} has quadrant {quadrant!r}; only 'all' is supported",
                         choices=("all",))
    centre = _floats(w.find("translation"), 3, f"{where}.{name}.translation") if w.find("translation") is not None \
        else np.zeros(3)
    if w.tag == "WrapSphere":
        r = float(_floats(w.find("radius"), 1, f"{where}.{name}.radius")[0])
    elif w.tag == "WrapEllipsoid":
        dims = _floats(w.find("dimensions"), 3, f"{where}.{name}.dimensions")
        if np.ptp(dims) > 1e-12 * max(dims.max(), 1e-300):
            raise ModelError(where, f"wrap object {name!r} is a WrapEllipsoid with unequal radii {dims.tolist()} m; "
                                    "only spheres (WrapSphere, or WrapEllipsoid with equal radii) are supported",
                             choices=("WrapSphere", "WrapEllipsoid with equal radii"))
        r = float(dims[0])
    else:
        raise ModelError(where, f"wrap object {name!r} is a {w.tag}; only WrapSphere and WrapEllipsoid with equal "
                                "radii are supported", choices=("WrapSphere", "WrapEllipsoid with equal radii"))
    if r <= 0:
        raise ModelError(where, f"wrap object {name!r} has radius {r} m; must be > 0")
    return centre, r


def _snap(direction: np.ndarray, axes: np.ndarray, used: set[int], what: str) -> np.ndarray:
    d = direction / np.linalg.norm(direction)
    cos = axes @ d
    for k in used:
        cos[k] = 0.0
    k = int(np.argmax(np.abs(cos)))
    if abs(cos[k]) < math.cos(math.radians(45.0)):
        raise ModelError("joint", f"no coordinate axis of the eye joint lies within 45° of the {what} direction "
                                  f"derived from the muscles ({np.round(d, 4).tolist()} in OpenSim ground)")
    used.add(k)
    return np.sign(cos[k]) * axes[k]


def osim_model_data(path: str | Path, eye: str = "right", *, muscle_names: Mapping[str, str] | None = None,
                    wrap: str = "opensim_sphere") -> dict[str, Any]:
    """The ``eye`` of an OpenSim model file as an eye-model dict (module docstring), for
    :meth:`allocator.EyeModel.from_dict`; ``wrap`` is checked there (the model owns its wraps)."""
    if eye not in ("right", "left"):
        raise ModelError("eye", f"unknown eye {eye!r}", choices=("right", "left"))
    p = Path(path)
    doc = _Doc(p)
    for what in doc.plugins():
        warnings.warn(f"{p.name}: ignored {what} (a plugin pip's OpenSim lacks)", OsimPluginWarning, stacklevel=3)

    names = dict(muscle_names_for(eye))
    if muscle_names is not None:
        if not isinstance(muscle_names, Mapping):
            raise ModelError("muscle_names", "must map LR, MR, SR, IR, SO, IO to the file's muscle names")
        bad = sorted(set(muscle_names) - set(_ORDER))
        if bad:
            raise ModelError(f"muscle_names.{bad[0]}", "is not one of our muscle names", choices=_ORDER)
        names.update({k: str(v) for k, v in muscle_names.items()})
    forces = doc.forces()

    # Muscles: path points (body, location) and the wrap object's name.
    raw: dict[str, dict[str, Any]] = {}
    for ours in _ORDER:
        fname = names[ours]
        el = forces.get(fname)
        if el is None:
            candidates = sorted(n for n, f in forces.items() if f.find("GeometryPath") is not None)
            raise ModelError(f"muscle_names.{ours}", f"no force named {fname!r} in {p.name}", choices=candidates)
        gp = el.find("GeometryPath")
        if gp is None:
            raise ModelError(f"muscles.{fname}", f"is a {el.tag} without a GeometryPath")
        pps = gp.find("PathPointSet")
        objs = pps.find("objects") if pps is not None else None
        points = []
        for pt in (objs if objs is not None else []):
            if pt.tag != "PathPoint":
                raise ModelError(f"muscles.{fname}.{pt.get('name')}", f"is a {pt.tag}; only fixed PathPoints are "
                                                                      "supported", choices=("PathPoint",))
            body = _text(pt.find("body")) or _frame_name(_text(pt.find("socket_parent_frame"))
                                                         or _text(pt.find("socket_parent_frame_connectee_name")))
            points.append((pt.get("name"), body, _floats(pt.find("location"), 3, f"muscles.{fname}.{pt.get('name')}")))
        pws = gp.find("PathWrapSet")
        pw_objs = pws.find("objects") if pws is not None else None
        wraps = [_text(w.find("wrap_object")) for w in (pw_objs if pw_objs is not None else [])]
        if len(wraps) != 1:
            raise ModelError(f"muscles.{fname}.PathWrapSet", f"must hold exactly one PathWrap, has {len(wraps)}")
        props = {}
        for tag in ("max_isometric_force", "optimal_fiber_length", "tendon_slack_length"):
            props[tag] = float(_floats(el.find(tag), 1, f"muscles.{fname}.{tag}")[0])
        if not props["max_isometric_force"] > 0:  # λ and the default upper bound divide by it
            raise ModelError(f"muscles.{fname}.max_isometric_force",
                             f"must be > 0 N, got {props['max_isometric_force']:g}")
        raw[ours] = {"name": fname, "points": points, "wrap": wraps[0], **props}

    # The eye body: the insertions' body; its joint from ground.
    eye_bodies = {pts[-1][1] for r in raw.values() for pts in [r["points"]] if pts}
    if len(eye_bodies) != 1:
        raise ModelError("muscles", f"the insertions (last path points) lie on several bodies {sorted(eye_bodies)}; "
                                    "they must all lie on the eye")
    eye_body = eye_bodies.pop()
    if eye_body not in doc.bodies or eye_body == "ground":
        raise ModelError("muscles", f"the insertions' body {eye_body!r} is not a moving body of the model")
    for ours, r in raw.items():
        pts = r["points"]
        ground = [q for q in pts[:-1] if q[1] == "ground"]
        if len(pts) not in (2, 3) or len(ground) != len(pts) - 1:
            raise ModelError(f"muscles.{r['name']}.PathPointSet",
                             "must be an origin and optionally a pulley on ground, then the insertion on "
                             f"{eye_body!r}; got {[(q[0], q[1]) for q in pts]}")
    joint_rows = [j for j in doc.joints() if j[2] == eye_body]
    if not joint_rows:
        raise ModelError("joint", f"no joint has the eye body {eye_body!r} as its child")
    joint, parent, _ = joint_rows[0]
    if parent != "ground":
        raise ModelError(f"joint.{joint.get('name')}", f"connects {eye_body!r} to {parent!r}; the eye joint's parent "
                                                       "must be ground (the head)", choices=("ground",))
    coords, axes_f = _rotation_axes(joint)
    tf, rf, tb, rb = doc.joint_frames(joint)

    def on_eye(loc: np.ndarray) -> np.ndarray:
        """Eye-body point → ground at q = 0, relative to the joint centre (m)."""
        return rf @ (rb.T @ (loc - tb))

    # Wrap spheres on the eye body.
    wobjs = _wrap_objects(doc.bodies[eye_body])
    spheres = {}
    for ours, r in raw.items():
        w = wobjs.get(r["wrap"])
        where = f"muscles.{r['name']}.PathWrap"
        if w is None:
            raise ModelError(where, f"wrap object {r['wrap']!r} is not on the eye body {eye_body!r}",
                             choices=sorted(wobjs))
        c, rad = _sphere(w, where)
        spheres[ours] = (on_eye(c), rad)

    origin = {k: r["points"][0][2] - tf for k, r in raw.items()}
    pulley = {k: (r["points"][1][2] - tf) if len(r["points"]) == 3 else None for k, r in raw.items()}
    insertion = {k: on_eye(r["points"][-1][2]) for k, r in raw.items()}

    # Head frame from the anatomy, snapped to the joint's coordinate axes (in ground).
    axes_g = (rf @ axes_f.T).T
    if len(axes_g) != 3:
        raise ModelError(f"joint.{joint.get('name')}", f"has {len(axes_g)} rotational coordinates; an eye joint needs 3")
    recti = ("LR", "MR", "SR", "IR")
    anterior = np.mean([insertion[k] for k in recti], axis=0) - np.mean([origin[k] for k in recti], axis=0)
    superior = insertion["SR"] - insertion["IR"]
    right = (insertion["LR"] - insertion["MR"]) * (1.0 if eye == "right" else -1.0)
    used: set[int] = set()
    rows = [_snap(right, axes_g, used, "subject's-right (temporal for the right eye)"),
            _snap(anterior, axes_g, used, "anterior"), _snap(superior, axes_g, used, "superior")]
    M = np.array(rows)
    if abs(np.linalg.det(M) - 1.0) > 1e-6 or np.abs(M @ M.T - np.eye(3)).max() > 1e-6:
        raise ModelError(f"joint.{joint.get('name')}", "the coordinate axes snapped to the anatomical directions do "
                                                       "not form a right-handed orthonormal frame")

    mm = lambda v: (M @ v) * 1e3  # noqa: E731 - ground (m, from the joint centre) → head (mm)
    radius_counts = Counter(round(s[1], 12) for s in spheres.values())
    globe_r = radius_counts.most_common(1)[0][0] * 1e3
    mass_kg = float(_floats(doc.bodies[eye_body].find("mass"), 1, f"{eye_body}.mass")[0])
    lr_force = raw["LR"]["max_isometric_force"]
    muscles = []
    for k in _ORDER:
        r = raw[k]
        muscles.append({
            "name": k,
            "long_name": f"{_LONG[k]} ({r['name']})",
            "origin_mm": mm(origin[k]).tolist(),
            "insertion_mm": mm(insertion[k]).tolist(),
            "pulley_mm": None if pulley[k] is None else mm(pulley[k]).tolist(),
            "lambda": r["max_isometric_force"] / lr_force,
            "max_force_N": r["max_isometric_force"],
            "optimal_fiber_length_mm": r["optimal_fiber_length"] * 1e3,
            "tendon_slack_length_mm": r["tendon_slack_length"] * 1e3,
            "wrap_centre_mm": mm(spheres[k][0]).tolist(),
            "wrap_radius_mm": spheres[k][1] * 1e3,
        })
        _check_fixed_segment(k, r["name"], muscles[-1])
    jm = EyeJoint(str(joint.get("name")), coords, (M @ axes_g.T).T, M, np.asarray(tf, dtype=float),
                  {k: raw[k]["name"] for k in _ORDER})
    data = {
        "schema": "eye-muscle-allocator/eye-model/1",
        "name": p.stem,
        "title": f"{doc.model.get('name', p.stem)} ({eye} eye, read from {p.name})",
        "eye": eye,
        "wrap": wrap,
        "muscle_set": "human",
        "globe": {"mass_g": mass_kg * 1e3 if mass_kg > 0 else 7.5, "radius_mm": globe_r},
        "sources": {"osim": f"{p.name} (OpenSim document version {doc.version}), joint {joint.get('name')}, "
                            f"eye body {eye_body}"},
        "muscles": muscles,
        "joint": jm.to_dict(),
    }
    return data


def _rotation_axes(joint: ET.Element) -> tuple[tuple[str, ...], np.ndarray]:
    """Coordinate names and their axes (joint parent frame) in rotation order."""
    name = joint.get("name")
    if joint.tag == "GimbalJoint":
        coords = tuple(c.get("name") for c in joint.iter("Coordinate"))
        if len(coords) != 3:
            raise ModelError(f"joint.{name}", "a GimbalJoint needs three coordinates")
        return coords, np.eye(3)
    if joint.tag != "CustomJoint":
        raise ModelError(f"joint.{name}", f"is a {joint.tag}; the eye joint must be a CustomJoint or GimbalJoint",
                         choices=("CustomJoint", "GimbalJoint"))
    st = joint.find("SpatialTransform")
    if st is None:
        raise ModelError(f"joint.{name}", "has no SpatialTransform")
    coords, axes = [], []
    for ta in st.findall("TransformAxis"):
        tname = ta.get("name", "")
        cnames = _text(ta.find("coordinates")).split()
        if tname.startswith("translation"):
            if cnames:
                raise ModelError(f"joint.{name}.{tname}", f"translates the eye with {cnames}; the eye may only rotate")
            continue
        if not cnames:
            continue
        if len(cnames) != 1:
            raise ModelError(f"joint.{name}.{tname}", f"couples coordinates {cnames}; one coordinate per rotation axis")
        fn = ta.find("function")
        lin = fn.find("LinearFunction") if fn is not None else None
        if fn is not None and len(fn) and (lin is None or not np.allclose(_floats(lin.find("coefficients"), 2,
                                                                                  f"joint.{name}.{tname}"), [1, 0])):
            raise ModelError(f"joint.{name}.{tname}", "its function must be the identity (LinearFunction 1 0)")
        ax = _floats(ta.find("axis"), 3, f"joint.{name}.{tname}.axis")
        coords.append(cnames[0])
        axes.append(ax / np.linalg.norm(ax))
    a = np.array(axes)
    if a.shape != (3, 3) or np.abs(a @ a.T - np.eye(3)).max() > 1e-9:
        raise ModelError(f"joint.{name}", "needs three mutually orthogonal rotation axes with one coordinate each")
    return tuple(coords), a


def _check_fixed_segment(ours: str, fname: str, m: dict[str, Any]) -> None:
    """Only the pulley → insertion segment may wrap: the fixed origin → pulley segment must miss the sphere
    (the sphere turns about its own centre when that is the joint centre, so this holds at every gaze)."""
    if m["pulley_mm"] is None:
        return
    o, p = np.array(m["origin_mm"]), np.array(m["pulley_mm"])
    c, r = np.array(m["wrap_centre_mm"]), m["wrap_radius_mm"]
    seg = p - o
    t = float(np.clip(np.dot(c - o, seg) / np.dot(seg, seg), 0.0, 1.0))
    if np.linalg.norm(o + t * seg - c) < r and np.linalg.norm(c) < 1e-9:
        raise ModelError(f"muscles.{fname}", "its origin → pulley segment passes through the wrap sphere; only the "
                                             "pulley → insertion segment may wrap")
