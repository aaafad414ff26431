"""An inline eye model: a custom geometry sent with the request instead of a bundled model's name.

The object has the schema of the bundled model files (``allocator/data/*.json``, what
``GET /v1/model`` describes and ``EyeModel.to_dict()`` writes), so a bundled file can be pasted and
edited. This schema checks types and sanity ranges; :meth:`allocator.EyeModel.from_dict` then checks
the geometry (an insertion inside the globe, an origin or pulley inside the wrap sphere, coincident
points, a centre–insertion–pulley line with no moment arm), and its errors are 422s whose field is
prefixed with ``model.``.

Points are in mm in the head frame (x temporal for the right eye, y anterior, z superior), origin
at the globe centre; the ``eye`` field says which eye the points describe.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, field_validator

from allocator import bundled_models
from allocator.model import WRAPS, get_wrap

from .common import FRAME, Eye, ModelName, RequestModel, finite, tagged_union

__all__ = ["ModelChoice", "InlineEyeModel", "InlineMuscle", "InlineGlobe", "COORDINATE_LIMIT_MM", "MAX_MUSCLES"]

#: Largest accepted |coordinate| of a point, mm: the orbit is about 50 mm deep, so more is a unit mistake.
COORDINATE_LIMIT_MM = 200.0
#: Most muscles (actuators) in one inline model.
MAX_MUSCLES = 16

Point = Annotated[
    list[finite(ge=-COORDINATE_LIMIT_MM, le=COORDINATE_LIMIT_MM)],
    Field(min_length=3, max_length=3),
]
Text = Annotated[str, Field(max_length=2000)]
Length = finite(gt=0.0, le=1000.0)


class InlineMuscle(RequestModel):
    """One muscle: its points (mm, head frame, globe centre at 0), strength and optional lengths."""

    name: str = Field(
        pattern=r"^[A-Za-z][A-Za-z0-9_]{0,31}$",
        description="Muscle name (LR, MR, SR, IR, SO, IO for a human set); per-muscle options and results use it.",
    )
    long_name: Annotated[str, Field(max_length=200)] | None = Field(None, description="Anatomical name.")
    origin_mm: Point = Field(description=f"Origin [x, y, z], mm, {FRAME}, globe centre at 0; outside the wrap sphere.")
    insertion_mm: Point = Field(
        description=f"Insertion on the globe in primary position [x, y, z], mm, {FRAME}; on or outside the globe."
    )
    pulley_mm: Point | None = Field(
        None,
        description=f"Pulley (or trochlea) [x, y, z], mm, {FRAME}; outside the wrap sphere, distinct from the origin "
        "and the insertion; null or absent: no pulley (the path runs straight from the origin).",
    )
    lam: finite(gt=0.0, le=100.0) = Field(  # type: ignore[valid-type]
        alias="lambda", description="λ: maximum force relative to the LR's, dimensionless, > 0 and ≤ 100."
    )
    max_force_N: finite(gt=0.0, le=1000.0) = Field(  # type: ignore[valid-type]
        description="Maximum isometric force, N, > 0 and ≤ 1000."
    )
    optimal_fiber_length_mm: Length | None = Field(  # type: ignore[valid-type]
        None, description="Optimal fibre length, mm, > 0 (needed by POST /v1/hold with physiology on)."
    )
    tendon_slack_length_mm: Length | None = Field(  # type: ignore[valid-type]
        None, description="Tendon slack length, mm, > 0 (needed by POST /v1/hold with physiology on)."
    )
    rest_length_mm: Length | None = Field(  # type: ignore[valid-type]
        None, description="Rest path length, mm, > 0; absent: the path length in primary position."
    )


class InlineGlobe(RequestModel):
    mass_g: finite(gt=0.0, le=1000.0) = Field(description="Globe mass, g, > 0 and ≤ 1000.")  # type: ignore[valid-type]
    radius_mm: finite(gt=0.0, le=100.0) = Field(description="Globe radius, mm, > 0 and ≤ 100.")  # type: ignore[valid-type]


class InlineEyeModel(RequestModel):
    """A custom geometry in the schema of the bundled model files (see GET /v1/model)."""

    name: str = Field(
        pattern=r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}$",
        description="Name of this geometry, echoed in results as `model`; not the name of a bundled model.",
    )
    title: Text | None = Field(None, description="Human-readable title.")
    schema_: Text | None = Field(None, alias="schema", description="File schema tag (accepted and ignored).")
    frame: Text | None = Field(None, description="Frame note of the file schema (accepted and ignored).")
    units: dict[str, Annotated[str, Field(max_length=64)]] | None = Field(
        None, max_length=16, description="Units note of the file schema (accepted and ignored)."
    )
    eye: Eye = Field("right", description="Eye the points describe; a request's `eye` for the other eye mirrors them.")
    # Inline muscles carry no per-muscle wrap keys (wrap_centre_mm/wrap_radius_mm), so only the built-in wraps
    # that require none are offered (opensim_sphere requires both).
    wrap: Literal[tuple(w for w in WRAPS if not get_wrap(w).required_muscle_keys)] = Field(  # type: ignore[valid-type]
        "virtual_globe", description="Wrap sphere: virtual_globe (each muscle's own, SEE++) or globe."
    )
    muscle_set: Literal["human", "custom"] = Field(
        "human", description="human: exactly LR, MR, SR, IR, SO, IO; custom: any 3 or more named actuators."
    )
    globe: InlineGlobe
    sources: dict[str, Text] | None = Field(None, max_length=32, description="Where the numbers come from.")
    muscles: list[InlineMuscle] = Field(min_length=1, max_length=MAX_MUSCLES, description="The muscles, in order.")

    @field_validator("name")
    @classmethod
    def _not_bundled(cls, v: str) -> str:
        # Results echo the name: a custom geometry must not pass for a bundled one.
        if v in bundled_models():
            raise ValueError(f"{v!r} is the name of a bundled model; give the custom geometry its own name")
        return v


def _model_form(v: object) -> str | None:
    if isinstance(v, str):
        return "model_name"
    if isinstance(v, (dict, InlineEyeModel)):
        return "model_inline"
    return None


#: A request's ``model``: a bundled model's name, or an inline geometry object.
ModelChoice = Annotated[
    tagged_union(
        "model_form",
        {"model_name": ModelName, "model_inline": InlineEyeModel},
        _model_form,
        "must be a bundled model name (GET /v1/model lists them) or an eye-model object",
    ),
    Field(
        description="Eye geometry: a bundled model's name (GET /v1/model lists them), or an inline model object in "
        "the schema of the bundled files (points in mm, head frame), checked by the library; default the server's "
        "DEFAULT_MODEL."
    ),
]
