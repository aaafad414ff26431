"""The eye model, public tier 2: the model class, its file-schema constants and model resolution.

:class:`EyeModel` and :func:`bundled_models` are also at the top level (:mod:`allocator`).
:attr:`EyeModel.reference_max_force` is the default upper force bound of every strategy
(:func:`allocator.model.default_upper`). The wrap registry (:class:`WrapGeometry`, :func:`register_wrap`)
holds every wrap mode a model may name. Units: mm, N; head frame of docs/model-and-frame.md.
"""

from ._api import resolve_model
from ._bounds import UPPER_DEFAULT_DOC, default_upper, upper_bounds, upper_source
from ._model import HUMAN_MUSCLES, WRAPS, EyeModel, bundled_models
from ._wraps import (
    WRAP_GEOMETRIES,
    WrapGeometry,
    WrapPaths,
    get_wrap,
    register_wrap,
    unregister_wrap,
)

__all__ = [
    "HUMAN_MUSCLES",
    "UPPER_DEFAULT_DOC",
    "WRAPS",
    "WRAP_GEOMETRIES",
    "EyeModel",
    "WrapGeometry",
    "WrapPaths",
    "bundled_models",
    "default_upper",
    "get_wrap",
    "register_wrap",
    "resolve_model",
    "unregister_wrap",
    "upper_bounds",
    "upper_source",
]
