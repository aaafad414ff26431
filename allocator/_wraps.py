"""Wrap geometries: how each muscle's path runs from pulley to insertion over the globe, one class each.

A wrap mode (:attr:`allocator.EyeModel.wrap`) is one registered :class:`WrapGeometry` subclass. It
declares its ``name``, a one-line ``description``, the muscle keys a model file must give with it
(``required_muscle_keys``), how each muscle's wrap sphere (centre, mm; radius, mm; globe frame, primary
position) and the insertion its path uses derive from the model data, its paths and its G over rotation
matrices (N, 3, 3), and whether the plain-float one-request path (:mod:`._small`) computes its G
(``small_path``). :class:`allocator.EyeModel` and :mod:`._small` ask the registered class of a model's
wrap; nothing else compares wrap names.

The built-in classes reuse the path maths where it lives: the centred sphere (``virtual_globe``,
``globe``) is :func:`._geometry.muscle_paths` with its one compiled G (:mod:`._moment_kernel`), OpenSim's
``WrapSphere`` (``opensim_sphere``) is :mod:`._wrap_opensim`.

A new wrap mode: a subclass here (or in a plug-in) passed to :func:`register_wrap`; see
docs/extending.md, "A new wrap geometry".
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

import numpy as np

from ._errors import ModelError
from ._geometry import muscle_paths
from ._wrap_opensim import opensim_sphere_paths

if TYPE_CHECKING:  # the model sits above this module
    from ._model import EyeModel

__all__ = ["WRAP_GEOMETRIES", "WrapGeometry", "WrapPaths", "get_wrap", "register_wrap", "unregister_wrap"]


class WrapPaths(Protocol):
    """What a wrap's :meth:`WrapGeometry.paths` returns: the interface of :class:`._geometry.MusclePaths`.

    Arrays (N, n) or (N, n, 3), mm: ``insertion``, ``tangent``, ``direction`` (unit), ``moment`` (moment of
    a 1 N pull about the globe centre, mm), ``wraps`` (bool), ``length``, ``arc``; and
    ``moment_matrix(lam)`` → G (N, 3, n), mm·λ."""

    insertion: np.ndarray
    tangent: np.ndarray
    direction: np.ndarray
    moment: np.ndarray
    wraps: np.ndarray
    length: np.ndarray
    arc: np.ndarray

    def moment_matrix(self, lam: np.ndarray) -> np.ndarray: ...


class WrapGeometry:
    """One wrap mode. Subclasses set the class attributes and implement :meth:`sphere` and :meth:`paths`;
    every method is a classmethod (a wrap holds no state: the model holds the data).

    ``required_muscle_keys``: muscle keys of the model file (``wrap_centre_mm``, ``wrap_radius_mm``, …)
    that every muscle must give with this wrap. ``small_path``: True only when G is the centred-sphere
    moment rule of :mod:`._geometry` on :meth:`sphere`'s radii (centre at the globe centre) and
    :meth:`path_insertion`'s points — the rule :func:`._small.moment_columns` evaluates in plain floats;
    otherwise one request goes through the batched engine (same answer, no fast path).
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    required_muscle_keys: ClassVar[tuple[str, ...]] = ()
    small_path: ClassVar[bool] = False

    @classmethod
    def sphere(cls, insertion: np.ndarray, globe_radius_mm: float, wrap_centre: np.ndarray | None,
               wrap_radius: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """Each muscle's wrap sphere from the model data: centre (..., 3) mm (globe frame, primary
        position) and radius (...) mm, for insertions (..., 3) mm — one muscle (3,) while a file is
        validated, all muscles (n, 3) for a model. ``wrap_centre``/``wrap_radius``: the file's
        ``wrap_centre_mm``/``wrap_radius_mm`` (None when absent)."""
        raise NotImplementedError

    @classmethod
    def path_insertion(cls, insertion: np.ndarray, globe_radius_mm: float) -> np.ndarray:
        """The insertions (n, 3) mm the paths use (primary position); by default the model's own."""
        return np.asarray(insertion)

    @classmethod
    def paths(cls, model: EyeModel, rotations: np.ndarray) -> WrapPaths:
        """Muscle paths of ``model`` for globe rotation matrices (N, 3, 3) (:class:`WrapPaths`)."""
        raise NotImplementedError

    @classmethod
    def moment_matrix(cls, model: EyeModel, rotations: np.ndarray) -> np.ndarray:
        """G for rotations (N, 3, 3) → (N, 3, n), mm·λ (``G @ F`` in N·mm): by default the paths' own."""
        return cls.paths(model, rotations).moment_matrix(model.lam)


class _CentredSphere(WrapGeometry):
    """A sphere about the globe centre per muscle: :func:`._geometry.muscle_paths` and its compiled G."""

    small_path = True

    @classmethod
    def sphere(cls, insertion, globe_radius_mm, wrap_centre, wrap_radius):
        ins = np.asarray(insertion)
        return np.zeros_like(ins, dtype=float), cls._radius(ins, globe_radius_mm)

    @classmethod
    def _radius(cls, insertion: np.ndarray, globe_radius_mm: float) -> np.ndarray:
        raise NotImplementedError

    @classmethod
    def paths(cls, model, rotations):
        # The same points as EyeModel.wrap_insertion / wrap_radius, without their registry look-ups.
        ins, r_globe = model.insertion, model.globe_radius_mm
        return muscle_paths(rotations, model.origin, cls.path_insertion(ins, r_globe), model.pulley,
                            cls._radius(ins, r_globe))


class VirtualGlobe(_CentredSphere):
    """SEE++: each muscle wraps its own sphere about the globe centre through its insertion, r = |I₀|."""

    name = "virtual_globe"
    description = "each muscle's own sphere about the globe centre through its insertion (SEE++)"

    @classmethod
    def _radius(cls, insertion, globe_radius_mm):
        return np.linalg.norm(insertion, axis=-1)


class Globe(_CentredSphere):
    """Every muscle wraps the globe itself; insertions are projected radially onto it."""

    name = "globe"
    description = "the globe itself, insertions projected radially onto it"

    @classmethod
    def _radius(cls, insertion, globe_radius_mm):
        return np.full(np.shape(insertion)[:-1], globe_radius_mm)

    @classmethod
    def path_insertion(cls, insertion, globe_radius_mm):
        return insertion * (globe_radius_mm / np.linalg.norm(insertion, axis=1))[:, None]


class OpenSimSphere(WrapGeometry):
    """OpenSim ``WrapSphere`` semantics on each muscle's own sphere (:mod:`._wrap_opensim`, numpy)."""

    name = "opensim_sphere"
    description = ("OpenSim WrapSphere on each muscle's own sphere (wrap_centre_mm, wrap_radius_mm); "
                   "the insertion may lie off it")
    required_muscle_keys = ("wrap_centre_mm", "wrap_radius_mm")

    @classmethod
    def sphere(cls, insertion, globe_radius_mm, wrap_centre, wrap_radius):
        return np.asarray(wrap_centre), np.asarray(wrap_radius)

    @classmethod
    def paths(cls, model, rotations):
        return opensim_sphere_paths(rotations, model.origin, model.insertion, model.pulley, model.wrap_centre,
                                    model.wrap_sphere_radius)


#: name → WrapGeometry subclass, in registration order (the order of error messages' choices).
WRAP_GEOMETRIES: dict[str, type[WrapGeometry]] = {}

_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


def register_wrap(cls: type[WrapGeometry], *, replace: bool = False) -> type[WrapGeometry]:
    """Add ``cls`` to :data:`WRAP_GEOMETRIES` under ``cls.name`` and return it (usable as a decorator).

    Checked here, so that a mistake fails at import: a :class:`WrapGeometry` subclass whose ``name`` is a
    lowercase identifier not taken (unless ``replace``), with a non-empty ``description``, a tuple of
    strings as ``required_muscle_keys`` and a bool ``small_path``."""
    if not (isinstance(cls, type) and issubclass(cls, WrapGeometry)):
        raise TypeError(f"register_wrap: {cls!r} is not a WrapGeometry subclass")
    name = getattr(cls, "name", None)
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(f"register_wrap: {cls.__name__}.name must be a lowercase identifier, got {name!r}")
    if name in WRAP_GEOMETRIES and WRAP_GEOMETRIES[name] is not cls and not replace:
        raise ValueError(f"register_wrap: a wrap named {name!r} is already registered")
    if not isinstance(cls.description, str) or not cls.description.strip():
        raise ValueError(f"register_wrap: {cls.__name__}.description must be a non-empty string")
    keys = cls.required_muscle_keys
    if not isinstance(keys, tuple) or not all(isinstance(k, str) for k in keys):
        raise ValueError(f"register_wrap: {cls.__name__}.required_muscle_keys must be a tuple of strings")
    if not isinstance(cls.small_path, bool):
        raise TypeError(f"register_wrap: {cls.__name__}.small_path must be a bool")
    WRAP_GEOMETRIES[name] = cls
    return cls


def unregister_wrap(name: str) -> type[WrapGeometry]:
    """Remove a wrap from the registry (tests, plug-ins) and return its class."""
    cls = get_wrap(name)
    del WRAP_GEOMETRIES[name]
    return cls


def get_wrap(name: Any) -> type[WrapGeometry]:
    """The class registered as ``name``; :class:`ModelError` on field ``wrap`` listing the choices otherwise."""
    try:
        return WRAP_GEOMETRIES[name]
    except (KeyError, TypeError):  # TypeError: an unhashable value
        raise ModelError("wrap", f"unknown wrap {name!r}", choices=tuple(WRAP_GEOMETRIES)) from None


for _cls in (VirtualGlobe, Globe, OpenSimSphere):
    register_wrap(_cls)
