"""The OpenSim side of reading a model: :func:`read_osim`, above the model it builds.

The reader itself (:mod:`allocator._osim`, XML → eye-model data) sits below :mod:`allocator._model` so
that :meth:`allocator.EyeModel.from_osim` needs nothing above the model; this module only names it here,
with the rest of the OpenSim interface.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from .._model import EyeModel
from .._osim import UPAT_MUSCLE_NAMES, OsimPluginWarning, muscle_names_for, strip_plugins

__all__ = ["OsimPluginWarning", "UPAT_MUSCLE_NAMES", "read_osim", "strip_plugins", "muscle_names_for"]


def read_osim(path: str | Path, eye: str = "right", *, muscle_names: Mapping[str, str] | None = None,
              wrap: str = "opensim_sphere") -> EyeModel:
    """Read the ``eye`` of an OpenSim model file into an :class:`~allocator.EyeModel`: the same as
    :meth:`allocator.EyeModel.from_osim` (what is read, the frame, the units: :mod:`allocator._osim`)."""
    return EyeModel.from_osim(path, eye, muscle_names=muscle_names, wrap=wrap)
