"""Service settings, read from environment variables (pydantic-settings).

Every variable is documented in docs/service.md (settings). Names are the plain upper-case field
names (``HOST``, ``PORT``, ...), no prefix. Values are validated when the app is created, so a bad
value stops the server at start-up with a message naming the variable.
"""

from __future__ import annotations

import os
from typing import Annotated, Any

from pydantic import Field, SecretStr, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

from allocator import bundled_models

__all__ = ["Settings", "DEFAULT_BODY_LIMIT_BYTES", "DEFAULT_BATCH_LIMIT", "DEFAULT_COST_BUDGET_S",
           "DEFAULT_MAX_CONCURRENT_SOLVES", "DEFAULT_MEMORY_BUDGET_BYTES"]

#: 16 MiB: room for a full default batch (100 000 torques with a per-row gaze is about 9 MB of JSON).
DEFAULT_BODY_LIMIT_BYTES = 16 * 1024 * 1024
DEFAULT_BATCH_LIMIT = 100_000
#: Default COST_BUDGET_S: one request may be estimated at most this many CPU seconds (the default
#: SOLVE_TIMEOUT_S), e.g. 100 000 rows of min_activation by enumeration, or about 600 rows by MILP.
DEFAULT_COST_BUDGET_S = 30.0
#: Default MEMORY_BUDGET_BYTES: the largest estimated peak memory of one request (1 GiB).
DEFAULT_MEMORY_BUDGET_BYTES = 1 << 30
#: Default MAX_CONCURRENT_SOLVES: the machine's cores (at least 2), so long solves use every core.
DEFAULT_MAX_CONCURRENT_SOLVES = max(2, os.cpu_count() or 2)
#: Hard ceiling for BATCH_LIMIT: beyond it one request's arrays stop fitting comfortably in memory.
MAX_BATCH_LIMIT = 1_000_000


class Settings(BaseSettings):
    """Configuration of one service process (each uvicorn worker reads the same environment)."""

    model_config = SettingsConfigDict(case_sensitive=False, extra="ignore", frozen=True)

    host: str = Field("127.0.0.1", description="Interface to listen on (used by `make serve` and `python -m service`).")
    port: int = Field(8000, ge=1, le=65535, description="TCP port to listen on.")
    workers: int = Field(1, ge=1, le=64, description="Number of uvicorn worker processes (the app is stateless).")
    batch_limit: int = Field(
        DEFAULT_BATCH_LIMIT, ge=1, le=MAX_BATCH_LIMIT,
        description="Most torques accepted by one POST /v1/allocate/batch request.",
    )
    body_limit_bytes: int = Field(
        DEFAULT_BODY_LIMIT_BYTES, ge=1024, description="Largest request body in bytes; larger bodies get 413."
    )
    default_model: str = Field("miller_demer", description="Bundled eye model used when a request names none.")
    api_token: SecretStr | None = Field(
        None, description="When set, every /v1 request needs the header `Authorization: Bearer <API_TOKEN>`."
    )
    cors_origins: Annotated[list[str], NoDecode] = Field(
        default_factory=list,
        description="Comma-separated browser origins allowed by CORS (e.g. `http://localhost:3000`); empty: no CORS.",
    )
    solve_timeout_s: float = Field(
        30.0, gt=0, le=3600,
        description="Seconds a request may spend solving before it is answered 504 (its solve process is "
        "then stopped).",
    )
    cost_budget_s: float = Field(
        DEFAULT_COST_BUDGET_S, gt=0, le=36000,
        description="Largest estimated CPU time of one request, s (rows × per-row cost of the strategy, method, "
        "backend and muscle count; see docs/reliability.md). A request estimated above it is answered 422 "
        "`over_cost_budget` before anything is solved.",
    )
    memory_budget_bytes: int = Field(
        DEFAULT_MEMORY_BUDGET_BYTES, ge=16 << 20, le=1 << 40,
        description="Largest estimated peak memory of one request, bytes (the strategy's declared memory for its rows, "
        "muscles and options plus the request's and answer's JSON; see docs/reliability.md). A request estimated "
        "above it is answered 422 `over_cost_budget` before anything is solved.",
    )
    solver_memory_limit_bytes: int | None = Field(
        None, ge=64 << 20, le=1 << 40,
        description="Address space a solver process may add to its start-up size for one solve, bytes (RLIMIT_AS); "
        "a solve that needs more stops with a 422 `over_memory_limit` answer instead of exhausting the host. "
        "Default: twice MEMORY_BUDGET_BYTES plus 256 MiB (estimates err high; allocators reserve more than they use).",
    )
    max_concurrent_solves: int = Field(
        DEFAULT_MAX_CONCURRENT_SOLVES, ge=1, le=64,
        description="Solves longer than a few milliseconds run in killable solver processes; at most this many "
        "per worker at once. A request finding them all busy is answered 503 (Retry-After) and /readyz says not "
        "ready.",
    )

    @property
    def solver_memory_limit(self) -> int:
        """SOLVER_MEMORY_LIMIT_BYTES, or its default from MEMORY_BUDGET_BYTES."""
        if self.solver_memory_limit_bytes is not None:
            return self.solver_memory_limit_bytes
        return 2 * self.memory_budget_bytes + (256 << 20)

    @field_validator("api_token", mode="before")
    @classmethod
    def _empty_token_is_none(cls, v: Any) -> Any:
        # An exported but empty API_TOKEN= would otherwise demand an empty bearer token.
        if isinstance(v, str) and not v.strip():
            return None
        return v

    @field_validator("cors_origins", mode="before")
    @classmethod
    def _split_origins(cls, v: Any) -> Any:
        if isinstance(v, str):
            return [o.strip() for o in v.split(",") if o.strip()]
        return v

    @field_validator("default_model")
    @classmethod
    def _known_model(cls, v: str) -> str:
        names = bundled_models()
        if v not in names:
            raise ValueError(f"unknown model {v!r}; bundled models: {', '.join(names)}")
        return v
