"""Option specifications and their parsers (muscles by name, units stated)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._errors import OptionError, UnknownMuscleError
from ._model import EyeModel

__all__ = ["KINDS", "OptionSpec", "FORCE_LIMIT_N", "WEIGHT_MIN", "WEIGHT_MAX", "PER_MUSCLE", "per_muscle", "muscle_list", "parse_float", "parse_bool", "parse_choice", "axis_vector"]

AXES = ("x", "y", "z")

#: Upper end of every force-valued option, N (about 60 × the strongest muscle's maximum force, 1.574 N):
#: a larger force is a unit mistake, not a force to allocate.
FORCE_LIMIT_N = 100.0
#: Range of every weight-valued option (1/N², 1/(N·mm)²): wider than any useful ratio of weights.
WEIGHT_MIN, WEIGHT_MAX = 1e-6, 1e6
#: ``OptionSpec.type`` of a per-muscle option.
PER_MUSCLE = "number | {muscle: number} | list"


#: What shape an option's value takes (``OptionSpec.kind``); each kind has one parser below and one
#: request schema in the service (``service/schemas/options.py``).
KINDS = (
    "number",       # one number, in ``unit``, within the limits
    "integer",      # one whole number, within the limits
    "bool",         # true or false
    "choice",       # one of ``choices`` (strings)
    "per_muscle",   # a number for every muscle, {muscle name: number}, or a list in model.muscles order
    "axes",         # a number for every head axis, {x, y, z} or [x, y, z]
    "muscles",      # a list of muscle names
    "numbers",      # a list of numbers (``max_items`` at most)
    "muscle_rows",  # a list of rows {muscle name: number} (``max_items`` rows at most)
)


@dataclass(frozen=True)
class OptionSpec:
    """One strategy option, complete enough to validate it and to document it.

    ``kind`` is one of :data:`KINDS` (when omitted: ``choice`` with choices, ``bool`` for a boolean
    default, else ``number``); ``type`` a short human-readable form of it. ``unit`` is the unit
    of every number in the value ("" for dimensionless numbers). ``ge``/``gt``/``le``/``lt`` bound
    every number in the value (inclusive / exclusive; in ``unit``): they are checked when the
    strategy is built (:meth:`check`) and published by the service. ``choices`` is the closed set of a
    ``choice`` (for ``backend``/``method`` the library's own registry of them). ``nullable``: ``None``
    (JSON null) is a valid value. ``max_items`` bounds the length of list-valued kinds.
    """

    name: str
    type: str
    default: Any
    doc: str
    unit: str = ""
    choices: tuple[str, ...] | None = None
    kind: str | None = None
    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None
    nullable: bool = False
    max_items: int | None = None

    def __post_init__(self) -> None:
        if self.kind is None:
            # The obvious cases need no kind: a closed set, a boolean, a number.
            inferred = ("choice" if self.choices is not None else
                        "bool" if isinstance(self.default, bool) or self.type == "bool" else
                        "integer" if self.type in ("int", "integer") else "number")
            object.__setattr__(self, "kind", inferred)
        if self.kind in ("number", "integer") and not (
            self.default is None or (isinstance(self.default, (int, float)) and not isinstance(self.default, bool))
        ):
            raise ValueError(f"OptionSpec {self.name!r}: default {self.default!r} is not a number; set kind "
                             f"(one of {', '.join(KINDS)})")
        if self.kind not in KINDS:
            raise ValueError(f"OptionSpec {self.name!r}: kind {self.kind!r} is not one of {', '.join(KINDS)}")
        if (self.kind == "choice") != (self.choices is not None):
            raise ValueError(f"OptionSpec {self.name!r}: choices go with kind 'choice' (and only with it)")
        if self.choices is not None:
            object.__setattr__(self, "choices", tuple(self.choices))

    @property
    def numeric(self) -> bool:
        """Whether the value holds numbers (and so has a unit and limits)."""
        return self.kind in ("number", "integer", "per_muscle", "axes", "numbers", "muscle_rows")

    def limits(self) -> dict[str, float]:
        """The bounds that are set, ``{"ge": 0.0, "le": 100.0}``."""
        return {k: v for k, v in (("ge", self.ge), ("gt", self.gt), ("le", self.le), ("lt", self.lt)) if v is not None}

    def range_text(self) -> str:
        """The limits in words, e.g. ``"0 ≤ value ≤ 100"`` ('' when unbounded)."""
        lo = f"{self.ge:g} ≤ " if self.ge is not None else (f"{self.gt:g} < " if self.gt is not None else "")
        hi = f" ≤ {self.le:g}" if self.le is not None else (f" < {self.lt:g}" if self.lt is not None else "")
        return f"{lo}value{hi}" if lo or hi else ""

    def check(self, field: str, value: Any) -> None:
        """Raise :class:`OptionError` naming ``field`` (``options.upper.SR``, ``options.alpha[1]``) when a
        number in ``value`` lies outside the limits. Shapes and types are left to the strategy's parser,
        which names the same fields."""
        if not self.numeric or not self.limits():
            return
        for f, x in _numbers(field, value):
            if self.ge is not None and x < self.ge:
                raise OptionError(f, f"must be ≥ {self.ge:g}, got {x:g}")
            if self.gt is not None and x <= self.gt:
                raise OptionError(f, f"must be > {self.gt:g}, got {x:g}")
            if self.le is not None and x > self.le:
                raise OptionError(f, f"must be ≤ {self.le:g}, got {x:g}")
            if self.lt is not None and x >= self.lt:
                raise OptionError(f, f"must be < {self.lt:g}, got {x:g}")

    def to_dict(self) -> dict[str, Any]:
        d = {"name": self.name, "type": self.type, "kind": self.kind, "default": self.default, "unit": self.unit,
             "doc": self.doc}
        if self.choices is not None:
            d["choices"] = list(self.choices)
        d.update(self.limits())
        if self.nullable:
            d["nullable"] = True
        if self.max_items is not None:
            d["max_items"] = self.max_items
        return d


def _numbers(field: str, value: Any) -> list[tuple[str, float]]:
    """Every real number inside ``value`` (mappings and sequences walked) with its field path; booleans,
    strings and non-finite numbers are skipped (the parsers reject them with their own message)."""
    if isinstance(value, bool) or value is None or isinstance(value, (str, bytes)):
        return []
    if isinstance(value, (int, float, np.integer, np.floating)):
        f = float(value)
        return [(field, f)] if math.isfinite(f) else []
    if isinstance(value, Mapping):
        return [p for k, v in value.items() for p in _numbers(f"{field}.{k}", v)]
    if isinstance(value, (Sequence, np.ndarray)):
        return [p for i, v in enumerate(list(value)) for p in _numbers(f"{field}[{i}]", v)]
    return []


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
