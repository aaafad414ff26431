"""Shared request/response building blocks: finite numbers, torques, gazes, muscles, eyes, models.

Frame of every vector (docs/model-and-frame.md): head-fixed, origin at the globe centre, x temporal for the
right eye, y anterior, z superior; torque components by the right-hand rule: +x elevation,
+y extorsion, +z adduction (right eye; for a left eye +y is intorsion and +z abduction, the axes are
the same). Units: mm, N, N·mm, degrees.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal, Union

import sys

from pydantic import BaseModel, ConfigDict, Discriminator, Field, GetJsonSchemaHandler, Tag, field_validator
from pydantic.json_schema import JsonSchemaValue
from pydantic_core import PydanticCustomError

from allocator import bundled_models
from allocator.geometry import GAZE_LIMIT_DEG, GAZE_LIMIT_REASON
from allocator.model import HUMAN_MUSCLES

__all__ = [
    "GAZE_LIMIT_DEG",
    "TORQUE_LIMIT_NMM",
    "DISCRIMINATOR_TAGS",
    "RequestModel",
    "ResponseModel",
    "finite",
    "Torque",
    "Vector3",
    "FickGaze",
    "RotationVectorGaze",
    "MatrixGaze",
    "Gaze",
    "GazeAngle",
    "MuscleName",
    "Eye",
    "ModelName",
    "ClosedMap",
    "OpenAPIDiscriminator",
    "OptionValue",
]

#: Largest accepted magnitude of each torque component, N·mm. The six muscles of the bundled models
#: produce at most about 85 N·mm (Σᵢ ‖gᵢ‖ × 1.471 N at primary position); a request ten times that
#: is a unit mistake (N·m, or mN·mm) rather than a torque to allocate.
TORQUE_LIMIT_NMM = 1000.0

FRAME = "head frame (x temporal for the right eye, y anterior, z superior)"
TORQUE_FRAME = f"N·mm, {FRAME}; +x elevation, +y extorsion, +z adduction for a right eye"

#: Tags of every callable discriminator in the schemas; error locations drop them (they name a
#: union branch, not a field the client wrote).
DISCRIMINATOR_TAGS: set[str] = set()


class RequestModel(BaseModel):
    """Base of request bodies: unknown fields are errors, numbers must be finite."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    def __reduce__(self) -> Any:
        # Long solves go to solver processes by pickle. The request classes generated from the strategy
        # registry (service.schemas.requests) are not module attributes, so pickle's by-reference lookup
        # fails for them: they travel by name and are rebuilt from the same registry in the child.
        cls = type(self)
        if getattr(sys.modules.get(cls.__module__), cls.__qualname__, None) is cls:
            return super().__reduce__()
        from allocator.formulations import STRATEGIES

        # The registry's classes go along by reference, so that a strategy registered at run time (a
        # plug-in) is registered in the solver process too.
        return (_rebuild_generated, (cls.__qualname__, self.__getstate__(), tuple(STRATEGIES.values())))


#: Request classes generated at run time (options and request models), by name: what a solver process
#: rebuilds a pickled request from. The first of a name wins (every app of one registry shares them).
GENERATED: dict[str, type[RequestModel]] = {}


def generated(cls: type[RequestModel]) -> type[RequestModel]:
    """Record a generated request class (see :data:`GENERATED`) and return it."""
    GENERATED.setdefault(cls.__qualname__, cls)
    return cls


def _rebuild_generated(name: str, state: dict[str, Any], strategies: tuple[type, ...] = ()) -> RequestModel:
    if name not in GENERATED:  # a fresh solver process: generate the sender's request schemas once
        from allocator.formulations import STRATEGIES, register_strategy

        from .requests import request_schemas

        for s in strategies:
            if STRATEGIES.get(s.name) is not s:
                register_strategy(s, replace=True)
        request_schemas()
    cls = GENERATED[name]
    obj = cls.__new__(cls)
    obj.__setstate__(state)
    return obj


class ResponseModel(BaseModel):
    """Base of response bodies (``extra="forbid"`` so that a field the schema lacks fails the tests)."""

    model_config = ConfigDict(extra="forbid")


def finite(*, ge: float | None = None, le: float | None = None, gt: float | None = None, **kw: Any) -> Any:
    """A strict, finite JSON number (no strings, booleans, NaN or ±Infinity) with optional bounds."""
    return Annotated[float, Field(strict=True, allow_inf_nan=False, ge=ge, le=le, gt=gt, **kw)]


class ClosedMap:
    """JSON-schema marker of a map whose keys follow a pattern (``dict[Pattern str, V]``). pydantic
    publishes it as ``patternProperties`` only, which leaves other keys open: generators type the
    values ``unknown | V`` (hey-api), or, with ``additionalProperties: false`` added, drop every key
    (openapi-python-client 0.29 generates an empty model). Published instead as the same constraint
    in the form every generator reads: ``additionalProperties: V`` (each value) and ``propertyNames``
    with the pattern (each key)."""

    def __get_pydantic_json_schema__(self, core_schema: Any, handler: GetJsonSchemaHandler) -> JsonSchemaValue:
        js = handler(core_schema)
        target = handler.resolve_ref_schema(js)
        patterns = target.pop("patternProperties", None)
        if patterns:
            (pattern, value), = patterns.items()
            target["additionalProperties"] = value
            target["propertyNames"] = {"pattern": pattern, **target.get("propertyNames", {})}
        return js


class OpenAPIDiscriminator:
    """JSON-schema marker of a union over an object property (``strategy``): adds the OpenAPI
    ``discriminator`` (property name and a mapping from each value to its member schema) that a
    callable pydantic :class:`Discriminator` does not emit, and publishes the property as required in
    every member, as OpenAPI asks of a discriminator (otherwise a value without it matches several
    members, and generated clients cannot tell them apart). ``default``: the value the server still
    assumes when the property is absent; the published schema states it in words, not as a default."""

    def __init__(self, prop: str, values: tuple[str, ...], default: str | None = None) -> None:
        self.prop, self.values, self.default = prop, values, default

    def __get_pydantic_json_schema__(self, core_schema: Any, handler: GetJsonSchemaHandler) -> JsonSchemaValue:
        js = handler(core_schema)
        members = js.get("oneOf", [])
        refs = [m.get("$ref") for m in members]
        if len(refs) != len(self.values) or not all(refs):  # pragma: no cover - members are models
            raise TypeError(f"a union over {self.prop!r} needs one model per value, got {members}")
        js["discriminator"] = {"propertyName": self.prop, "mapping": dict(zip(self.values, refs))}
        for m in members:
            target = handler.resolve_ref_schema(m)
            required = target.setdefault("required", [])
            if self.prop not in required:
                required.insert(0, self.prop)
            prop = target.get("properties", {}).get(self.prop, {})
            if prop.pop("default", None) is not None:
                prop["description"] = (prop.get("description", "") + " The server takes a body without it as "
                                       f"{self.default}; the schema requires it so that clients can tell the "
                                       "members apart.").strip()
        return js


def tagged_union(name: str, tags: dict[str, Any], pick: Any, message: str, context: dict[str, str] | None = None,
                 discriminator: OpenAPIDiscriminator | None = None) -> Any:
    """A union whose branch is chosen by ``pick(value) -> tag | None`` (errors come from that branch
    only); ``None`` gives the error type ``name`` with ``message`` and the error's ``ctx`` ``context``.
    ``discriminator``: the OpenAPI discriminator to publish, when the tags are values of a property."""
    DISCRIMINATOR_TAGS.update(tags)
    members = tuple(Annotated[t, Tag(k)] for k, t in tags.items())
    union = Annotated[
        Union[members],
        Discriminator(pick, custom_error_type=name, custom_error_message=message, custom_error_context=context),
    ]
    return union if discriminator is None else Annotated[union, discriminator]


#: The JSON value of one strategy option, as a response echoes it: a number, an integer, true/false, a
#: choice, null, a list (muscle names, numbers, or rows {muscle: number}) or an object ({muscle: number}
#: or {x, y, z}). The exact form of each option is its request schema (``<Strategy>Options``).
OptionScalar = Union[bool, int, float, str]
OptionValue = Annotated[
    Union[OptionScalar, list[Union[float, str, dict[str, float]]], dict[str, float], None],
    Field(description="An option's value: a number, true/false, a choice, null, a list or an object of numbers "
          "(the request schema of the strategy's options has the exact form)."),
]


TorqueComponent = finite(ge=-TORQUE_LIMIT_NMM, le=TORQUE_LIMIT_NMM)
Torque = Annotated[
    list[TorqueComponent],
    Field(
        min_length=3, max_length=3,
        description=f"Requested torque [x, y, z], {TORQUE_FRAME}. Each component within "
        f"±{TORQUE_LIMIT_NMM:g} N·mm.",
        examples=[[1.0, 0.0, 0.0]],
    ),
]
Vector3 = Annotated[list[float], Field(min_length=3, max_length=3)]

MuscleName = Literal[HUMAN_MUSCLES]  # type: ignore[valid-type]
Eye = Literal["right", "left"]
ModelName = Literal[bundled_models()]  # type: ignore[valid-type]

GazeAngle = finite(ge=-GAZE_LIMIT_DEG, le=GAZE_LIMIT_DEG)


def _angle_error(angle: float) -> PydanticCustomError:
    return PydanticCustomError(
        "gaze_range", f"the rotation angle is {angle:.4g}°, at most {GAZE_LIMIT_DEG:g}° is accepted: {GAZE_LIMIT_REASON}"
    )


class FickGaze(RequestModel):
    """Direction of the line of sight by Fick angles; torsion follows Listing's law."""

    horizontal_deg: GazeAngle = Field(
        description="Horizontal Fick angle, degrees, rotation about the head z axis applied first; "
        "+ = adduction (towards the nose) for either eye. Within ±50°.",
        examples=[10.0],
    )
    vertical_deg: GazeAngle = Field(
        description="Vertical Fick angle, degrees, about the carried x axis; + = elevation. Within ±50°.",
        examples=[5.0],
    )


class RotationVectorGaze(RequestModel):
    """An explicit globe rotation from primary position, axis × angle."""

    rotation_vector_deg: Annotated[list[GazeAngle], Field(min_length=3, max_length=3)] = Field(
        description=f"Rotation vector [x, y, z], degrees (axis × angle), {FRAME}; "
        "its length (the rotation angle) at most 50°.",
        examples=[[0.0, 0.0, 10.0]],
    )

    @field_validator("rotation_vector_deg")
    @classmethod
    def _angle(cls, v: list[float]) -> list[float]:
        angle = math.sqrt(sum(x * x for x in v))
        if angle > GAZE_LIMIT_DEG:
            raise _angle_error(angle)
        return v


class MatrixGaze(RequestModel):
    """An explicit globe rotation matrix."""

    matrix: Annotated[
        list[Annotated[list[finite(ge=-1.0, le=1.0)], Field(min_length=3, max_length=3)]],
        Field(min_length=3, max_length=3),
    ] = Field(
        description=f"3×3 rotation matrix (rows), dimensionless, mapping globe coordinates in primary "
        f"position to the {FRAME}; orthonormal to 1e-6, determinant +1, rotation angle at most 50°.",
        examples=[[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]],
    )

    @field_validator("matrix")
    @classmethod
    def _angle(cls, m: list[list[float]]) -> list[list[float]]:
        # Rotation angle from the trace (cos θ = (tr R − 1)/2); orthonormality is checked by the library.
        c = max(-1.0, min(1.0, (m[0][0] + m[1][1] + m[2][2] - 1.0) / 2.0))
        angle = math.degrees(math.acos(c))
        if angle > GAZE_LIMIT_DEG + 1e-9:
            raise _angle_error(angle)
        return m


def _gaze_form(v: Any) -> str | None:
    if isinstance(v, dict):
        if "matrix" in v:
            return "gaze_matrix"
        if "rotation_vector_deg" in v:
            return "gaze_rotation_vector"
        return "gaze_fick"
    if isinstance(v, FickGaze):
        return "gaze_fick"
    if isinstance(v, RotationVectorGaze):
        return "gaze_rotation_vector"
    if isinstance(v, MatrixGaze):
        return "gaze_matrix"
    return None


Gaze = Annotated[
    tagged_union(
        "gaze_form",
        {"gaze_fick": FickGaze, "gaze_rotation_vector": RotationVectorGaze, "gaze_matrix": MatrixGaze},
        _gaze_form,
        "must be an object: {horizontal_deg, vertical_deg}, {rotation_vector_deg} or {matrix}",
    ),
    Field(description="Gaze (globe orientation): Fick angles with Listing's law, a rotation vector, or a matrix."),
]
