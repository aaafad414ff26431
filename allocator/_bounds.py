"""The default upper force bound, from the model: one place for every strategy and the attainable set.

G is λ-scaled (column i is λᵢ × moment arm i), so activation forces F are in reference-muscle-equivalent
newtons and one number is 100 % activation for every muscle: :attr:`EyeModel.reference_max_force`, the
reference muscle's maximum force (``max_force_N`` / ``lambda`` of the muscle with λ = 1 in the model
data; the LR's 1.471 N for the bundled ``miller_demer`` and ``volkmann``). That is the default upper
bound of ``nonnegative_qp``, ``min_activation`` (a box constraint), ``pseudo_inverse`` (the
``above_maximum`` threshold) and of the attainable set; a result says which bound it used and where it
came from (``upper``, ``upper_source``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ._model import EyeModel
from ._options import parse_float, per_muscle

__all__ = ["UPPER_DEFAULT_DOC", "default_upper", "upper_bounds", "upper_source"]

#: How option documentation states the default (the option's listed default is ``None``).
UPPER_DEFAULT_DOC = (
    "default: the model's reference maximum force (EyeModel.reference_max_force: the max_force_N of the "
    "muscle with λ = 1, the LR's 1.471 N in the bundled models) = 100 % activation"
)


def default_upper(model: EyeModel) -> float:
    """The default upper bound, N (reference-muscle-equivalent): :attr:`EyeModel.reference_max_force`."""
    return model.reference_max_force


def upper_bounds(field: str, value: Any, model: EyeModel, *, positive: bool = False) -> np.ndarray:
    """(n,) upper bounds, N: ``value`` (number, ``{muscle: number}`` or list; each ≥ 0, or > 0 with
    ``positive``) with muscles not given — or all, for ``None`` — at :func:`default_upper`."""
    return per_muscle(field, value, model, default_upper(model),
                      lambda f, v: parse_float(f, v, minimum=0.0, strict=positive))


def upper_source(options: Mapping[str, Any], model: EyeModel) -> str:
    """Where the upper bounds of an allocation came from, in words (for results)."""
    ref = (f"model {model.name!r} reference muscle {model.reference_muscle} max_force_N "
           f"{model.reference_max_force:g} N")
    value = options.get("upper")
    if value is None:
        return ref
    if isinstance(value, Mapping):
        return f"options.upper for {', '.join(map(str, value))}; the others {ref}"
    return "options.upper"
