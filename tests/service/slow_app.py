"""A test double of the service for the real-uvicorn fault tests: ``uvicorn tests.service.slow_app:create_app --factory``.

The app is the real one; only POST /v1/allocate's solve is wrapped so that it first touches the file
named by ``SLOW_MARKER`` (so a test knows the solve has started) and then sleeps ``SLOW_SOLVE_S``
seconds. Everything else (settings from the environment, middleware, error handling) is unchanged.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

from fastapi import FastAPI

from service import adapter
from service.app import create_app as real_create_app

_real_allocate_one = adapter.allocate_one


def _slow_allocate_one(req: Any, default_model: str) -> dict[str, Any]:
    marker = os.environ.get("SLOW_MARKER")
    if marker:
        Path(marker).write_text(str(time.time()))
    time.sleep(float(os.environ.get("SLOW_SOLVE_S", "1.0")))
    return _real_allocate_one(req, default_model)


def create_app() -> FastAPI:
    adapter.allocate_one = _slow_allocate_one
    return real_create_app()
