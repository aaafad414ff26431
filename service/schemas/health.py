"""GET /healthz and GET /readyz."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .common import ResponseModel

__all__ = ["HealthResponse", "ReadyResponse"]


class HealthResponse(ResponseModel):
    status: Literal["ok"] = Field(description="The process is up and answering.")


class ReadyResponse(ResponseModel):
    status: Literal["ready", "not_ready"] = Field(description="ready: the default model loads and a test solve works.")
    model: str | None = Field(description="The default model's name (null when it failed to load).")
    content_hash: str | None = Field(description="SHA-256 of the default model's numbers.")
    backends: list[str] = Field(description="nonnegative_qp backends that import on this server.")
    unavailable_backends: list[str] = Field(description="Known backends whose packages do not import here.")
    problems: list[str] = Field(description="What is wrong, in words; empty when ready.")
