"""GET /v1/model: the geometry in use and its moment matrix G at an optional gaze."""

from __future__ import annotations

from typing import Annotated

from pydantic import ConfigDict, Field

from .common import FRAME, GAZE_LIMIT_DEG, Eye, FickGaze, ModelName, RequestModel, ResponseModel, Vector3

__all__ = ["ModelQuery", "ModelResponse", "MuscleInfo", "GlobeInfo"]

QueryAngle = Annotated[float, Field(ge=-GAZE_LIMIT_DEG, le=GAZE_LIMIT_DEG, allow_inf_nan=False)]


class ModelQuery(RequestModel):
    """Query parameters (unknown parameters are rejected)."""

    # Query strings are text: numbers are parsed from it, so this model is not strict.
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    model: ModelName | None = Field(None, description="Bundled geometry; default the server's DEFAULT_MODEL.")
    eye: Eye | None = Field(None, description="Eye; default the model's own.")
    horizontal_deg: QueryAngle | None = Field(
        None, description="Horizontal Fick gaze angle for G, degrees, + = adduction; within ±50°. Absent: 0."
    )
    vertical_deg: QueryAngle | None = Field(
        None, description="Vertical Fick gaze angle for G, degrees, + = elevation; within ±50°. Absent: 0."
    )


class MuscleInfo(ResponseModel):
    long_name: str = Field(description="Anatomical name.")
    origin_mm: Vector3 = Field(description=f"Origin [x, y, z], mm, {FRAME}, globe centre at 0.")
    insertion_mm: Vector3 = Field(description=f"Insertion on the globe in primary position [x, y, z], mm, {FRAME}.")
    pulley_mm: Vector3 | None = Field(description=f"Pulley (or trochlea) [x, y, z], mm, {FRAME}; null: none.")
    lam: float = Field(alias="lambda", description="λᵢ: maximum force relative to the LR's, dimensionless.")
    max_force_N: float = Field(description="Maximum isometric force, N.")
    optimal_fiber_length_mm: float | None = Field(None, description="Optimal fibre length, mm.")
    tendon_slack_length_mm: float | None = Field(None, description="Tendon slack length, mm.")
    moment_column_mm: Vector3 = Field(
        description=f"Column gᵢ of G at the gaze, [x, y, z] in mm = N·mm per N of F, {FRAME} (λ-scaled)."
    )
    path_length_mm: float = Field(description="Path length origin → pulley → globe → insertion at the gaze, mm.")

    model_config = ConfigDict(extra="forbid", populate_by_name=True, serialize_by_alias=True)


class GlobeInfo(ResponseModel):
    mass_g: float = Field(description="Globe mass, g.")
    radius_mm: float = Field(description="Globe radius, mm.")
    inertia_kg_mm2: float = Field(description="Moment of inertia (2/5) M R² of a uniform sphere, kg·mm².")


class ModelResponse(ResponseModel):
    name: str = Field(description="Model name.")
    title: str = Field(description="Human-readable title.")
    eye: Eye = Field(description="Eye the geometry describes (a left eye is the mirror image: x negated).")
    wrap: str = Field(description="Wrap sphere: virtual_globe (each muscle's own through its insertion) or globe.")
    muscle_set: str = Field(description="human (the six extraocular muscles) or custom.")
    content_hash: str = Field(description="SHA-256 of the model's numbers (identifies the geometry, not the file).")
    sources: dict[str, str] = Field(description="Where the numbers come from.")
    frame: str = Field(description="The coordinate frame of every vector in this response.")
    muscles: list[str] = Field(description="Muscle names, in the model's order (the column order of G).")
    globe: GlobeInfo
    gaze: FickGaze | None = Field(description="Fick gaze of moment_matrix, degrees; null: primary position.")
    moment_matrix: list[list[float]] = Field(
        description=f"G at the gaze, 3 × n, mm (N·mm per N), rows x, y, z of the {FRAME}; G F is the torque."
    )
    by_muscle: dict[str, MuscleInfo] = Field(description="Per-muscle geometry and strength, keyed by muscle name.")
    available_models: list[str] = Field(description="Every bundled model name on this server.")
