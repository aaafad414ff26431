"""Strategy option models, generated from the library's option specifications.

Nothing here names a strategy or an option: :func:`options_model` turns a strategy's
``options_spec`` (:class:`allocator.formulations.OptionSpec`: kind, default, unit, limits, choices)
into a request model, so a strategy added to the library's registry gets its schema, limits, units
and descriptions in the service with no edit here. Defaults are the library's; muscles are addressed
by name (objects keyed by muscle name); every number is a strict, finite JSON number within the
option's limits.
"""

from __future__ import annotations

import copy
import re
from functools import lru_cache
from typing import Annotated, Any, Literal

from pydantic import Field, StrictBool, create_model

from allocator.formulations import OptionSpec, Strategy

from .common import ClosedMap, RequestModel, finite, generated, tagged_union
from .eye_model import MAX_MUSCLES

#: A muscle named in an option. Not a closed set: a request may carry an inline model with muscles of its
#: own (``M0``, ``LR2``…), so the name is checked by the library against the request's model (a 422
#: naming the option and that model's muscles, e.g. LR, MR, SR, IR, SO, IO for the bundled models).
OptionMuscle = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Za-z][A-Za-z0-9_.-]*$",
                                    description="A muscle name of the request's model (LR, MR, SR, IR, SO, IO "
                                                "for the bundled models).")]

__all__ = ["options_model", "option_type", "option_description", "camel", "accepted_forms"]

AXES = ("x", "y", "z")


def camel(name: str) -> str:
    """``axis_weights`` → ``AxisWeights`` (names of generated component schemas)."""
    return "".join(p[:1].upper() + p[1:] for p in re.split(r"[_\W]+", name) if p)


def option_description(spec: OptionSpec) -> str:
    """The spec's meaning, then the unit of its numbers and their range, in words."""
    text = spec.doc.rstrip()
    if spec.numeric:
        text += f" Unit: {spec.unit or 'dimensionless'}."
        if spec.range_text():
            text += f" Range: {spec.range_text()}" + (" for each value." if spec.kind != "number" else ".")
    if spec.kind == "per_muscle":
        text += " A number for every muscle, or an object {muscle name: number} (muscles not named keep the default)."
    if spec.kind == "axes":
        text += " A number for every head-frame axis, or an object {x, y, z} (axes not named keep the default)."
    if spec.max_items is not None:
        text += f" At most {spec.max_items} items."
    return text


def _number(spec: OptionSpec) -> Any:
    if spec.kind == "integer":
        return Annotated[int, Field(strict=True, **spec.limits())]
    return finite(**spec.limits())


def _scalar_or_mapping(v: Any) -> str | None:
    if isinstance(v, dict):
        return "per_muscle_mapping"
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return "per_muscle_scalar"
    return None


def _scalar_or_axes(v: Any) -> str | None:
    if isinstance(v, (dict, RequestModel)):
        return "axis_mapping"
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return "axis_scalar"
    return None


#: The JSON forms the service accepts for each option kind, in words (GET /v1/strategies ``type``). The
#: library also takes lists for ``per_muscle`` and ``axes`` options; a request body does not (muscles
#: are addressed by name, axes by x, y, z).
_FORMS = {
    "per_muscle": "number | {muscle: number}",
    "axes": "number | {x, y, z}",
    "muscle_rows": "list of rows {muscle: number}",
}


def accepted_forms(kind: str, library_type: str) -> str:
    """The ``type`` text of an option of ``kind`` as the service takes it (``library_type`` otherwise)."""
    return _FORMS.get(kind, library_type)


#: ``{x, y, z}`` classes by (option name, unit, limits), and the component names taken.
_AXES_MODELS: dict[tuple[Any, ...], type[RequestModel]] = {}


def _axes_model(owner: type[Strategy], name: str, unit: str, limits: tuple[tuple[str, float], ...]) -> type[RequestModel]:
    """``{x, y, z}`` object of an ``axes`` option; one class per (option name, unit, limits), so that
    strategies sharing an option share its component schema. The first is named for the option
    (``AxisWeights``); one with other limits for its strategy too (``RecruitmentAxisWeights``), so that
    every component schema has its own name and title."""
    key = (name, unit, limits)
    if key in _AXES_MODELS:
        return _AXES_MODELS[key]
    taken = {m.__name__ for m in _AXES_MODELS.values()}
    title = camel(name) if camel(name) not in taken else f"{owner.__name__}{camel(name)}"
    num = finite(**dict(limits))
    probe = OptionSpec(name, "", None, "", unit, kind="number", **dict(limits))
    fields = {
        a: (num | None, Field(None, description=f"The {a} component (head frame). Unit: {unit or 'dimensionless'}."
                              + (f" Range: {probe.range_text()}." if probe.range_text() else "")))
        for a in AXES
    }
    model = generated(create_model(title, __base__=RequestModel, __doc__=f"Per-axis {name} (head frame); axes not named "
                          "keep the default.", **fields))
    _AXES_MODELS[key] = model
    return model


def _muscle_map(num: Any, **limits: Any) -> Any:
    """``{muscle name: number}``, closed to keys that are not muscle names (:class:`ClosedMap`)."""
    return Annotated[dict[OptionMuscle, num], Field(max_length=MAX_MUSCLES, **limits), ClosedMap()]


def option_type(spec: OptionSpec, owner: type[Strategy] | None = None) -> Any:
    """The pydantic type of one option's value (``| None`` when the spec is nullable); ``owner``: the
    strategy declaring it (names an ``axes`` option's component schema when its limits are its own)."""
    k = spec.kind
    if k in ("number", "integer"):
        t: Any = _number(spec)
    elif k == "bool":
        t = StrictBool
    elif k == "choice":
        t = Literal[spec.choices]  # type: ignore[valid-type]
    elif k == "per_muscle":
        num = _number(spec)
        t = tagged_union(
            "per_muscle",
            {"per_muscle_scalar": num, "per_muscle_mapping": _muscle_map(num)},
            _scalar_or_mapping,
            "must be a number (for every muscle) or an object {muscle name: number}",
        )
    elif k == "axes":
        t = tagged_union(
            spec.name,
            {"axis_scalar": _number(spec), "axis_mapping": _axes_model(owner or Strategy, spec.name, spec.unit,
                                                      tuple(spec.limits().items()))},
            _scalar_or_axes,
            "must be a number (for every axis) or an object {x, y, z}",
        )
    elif k == "muscles":
        t = Annotated[list[OptionMuscle], Field(max_length=spec.max_items or MAX_MUSCLES)]
    elif k == "numbers":
        t = Annotated[list[_number(spec)], Field(min_length=1, max_length=spec.max_items or MAX_MUSCLES)]
    elif k == "muscle_rows":
        row = _muscle_map(_number(spec), min_length=1)
        t = Annotated[list[row], Field(min_length=1, max_length=spec.max_items or MAX_MUSCLES)]
    else:  # pragma: no cover - OptionSpec checks its kind
        raise ValueError(f"option {spec.name!r}: no request schema for kind {spec.kind!r}")
    return t | None if spec.nullable else t


def _field(spec: OptionSpec, owner: type[Strategy]) -> tuple[Any, Any]:
    # A mutable default (``[]``) is copied by pydantic for every instance, and stays in the schema.
    return option_type(spec, owner), Field(copy.deepcopy(spec.default), description=option_description(spec))


@lru_cache(maxsize=None)
def options_model(cls: type[Strategy]) -> type[RequestModel]:
    """The request model of ``cls``'s options, named ``<Class>Options`` (e.g. ``NonnegativeQPOptions``)."""
    fields = {s.name: _field(s, cls) for s in cls.options_spec}
    return generated(create_model(f"{cls.__name__}Options", __base__=RequestModel,
                        __doc__=f"Options of strategy {cls.name}: {cls.description}", **fields))
