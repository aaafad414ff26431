"""Option specifications and their parsers (muscles by name, units stated)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._errors import OptionError, UnknownMuscleError
from ._model import EyeModel

__all__ = ["OptionSpec", "per_muscle", "muscle_list", "parse_float", "parse_bool", "parse_choice", "axis_vector"]

AXES = ("x", "y", "z")


@dataclass(frozen=True)
class OptionSpec:
    """One strategy option: ``type`` is a short human-readable type, ``unit`` may be empty."""

    name: str
    type: str
    default: Any
    doc: str
    unit: str = ""
    choices: tuple[str, ...] | None = None

    def to_dict(self) -> dict[str, Any]:
        d = {"name": self.name, "type": self.type, "default": self.default, "unit": self.unit, "doc": self.doc}
        if self.choices is not None:
            d["choices"] = list(self.choices)
        return d


def _number(field: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise OptionError(field, f"must be a number, got {type(v).__name__}")
    f = float(v)
    if not math.isfinite(f):
        raise OptionError(field, "must be finite (no NaN or infinity)")
    return f


def parse_float(field: str, v: Any, *, minimum: float | None = None, strict: bool = False) -> float:
    f = _number(field, v)
    if minimum is not None and (f < minimum or (strict and f == minimum)):
        raise OptionError(field, f"must be {'>' if strict else '≥'} {minimum:g}, got {f:g}")
    return f


def parse_bool(field: str, v: Any) -> bool:
    if isinstance(v, bool):
        return v
    if isinstance(v, str) and v.lower() in ("true", "false", "1", "0", "yes", "no"):
        return v.lower() in ("true", "1", "yes")
    raise OptionError(field, f"must be true or false, got {v!r}")


def parse_choice(field: str, v: Any, choices: Sequence[str]) -> str:
    if not isinstance(v, str) or v not in choices:
        raise OptionError(field, f"unknown value {v!r}", choices=choices)
    return v


def per_muscle(
    field: str,
    value: Any,
    model: EyeModel,
    default: float,
    check: Callable[[str, float], float] | None = None,
) -> np.ndarray:
    """A per-muscle quantity: a scalar for all muscles, a mapping ``{muscle: value}`` (others take the
    default) or a sequence in :attr:`EyeModel.muscles` order. Returns an (n,) float array."""
    n = model.n_muscles
    chk = check or _number
    if value is None:
        return np.full(n, float(default))
    if isinstance(value, Mapping):
        out = np.full(n, float(default))
        for k, v in value.items():
            out[model.index(k, f"{field}.{k}")] = chk(f"{field}.{k}", v)
        return out
    if isinstance(value, (str, bytes)):
        raise OptionError(field, "must be a number, a {muscle: number} mapping, or a list in model.muscles order")
    if isinstance(value, (Sequence, np.ndarray)):
        vals = list(np.asarray(value, dtype=object).ravel()) if isinstance(value, np.ndarray) else list(value)
        if len(vals) != n:
            raise OptionError(field, f"a list must have one value per muscle ({n}: {', '.join(model.muscles)}), got {len(vals)}")
        return np.array([chk(f"{field}.{m}", v) for m, v in zip(model.muscles, vals)])
    return np.full(n, chk(field, value))


def muscle_list(field: str, value: Any, model: EyeModel) -> tuple[str, ...]:
    """A list of muscle names (each validated)."""
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, (Sequence, np.ndarray)):
        raise OptionError(field, "must be a list of muscle names", choices=model.muscles)
    out = []
    for k, m in enumerate(value):
        if not isinstance(m, str):
            raise UnknownMuscleError(f"{field}[{k}]", f"must be a muscle name, got {m!r}", choices=model.muscles)
        model.index(m, f"{field}[{k}]")
        if m not in out:
            out.append(m)
    return tuple(out)


def axis_vector(field: str, value: Any, default: float = 1.0) -> np.ndarray:
    """A 3-vector over the head axes: a scalar, ``{"x": .., "y": .., "z": ..}`` or ``[x, y, z]``; all > 0."""
    def pos(f: str, v: Any) -> float:
        return parse_float(f, v, minimum=0.0, strict=True)

    if value is None:
        return np.full(3, default)
    if isinstance(value, Mapping):
        out = np.full(3, default)
        for k, v in value.items():
            if k not in AXES:
                raise OptionError(f"{field}.{k}", "unknown axis", choices=AXES)
            out[AXES.index(k)] = pos(f"{field}.{k}", v)
        return out
    if isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, (str, bytes)):
        vals = list(value)
        if len(vals) != 3:
            raise OptionError(field, f"must have three values [x, y, z], got {len(vals)}")
        return np.array([pos(f"{field}.{a}", v) for a, v in zip(AXES, vals)])
    return np.full(3, pos(field, value))
