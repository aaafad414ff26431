"""A test double of the service for the real-uvicorn fault tests: ``uvicorn tests.service.slow_app:create_app --factory``.

The app is the real one; only POST /v1/allocate's solve is wrapped so that it first touches the file
named by ``SLOW_MARKER`` (so a test knows the solve has started) and then sleeps ``SLOW_SOLVE_S``
seconds (the torque FAILING_TORQUE raises instead); and every solve counts as long (a solver process). Everything else (settings from the environment, middleware, error handling) is unchanged.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

from fastapi import FastAPI

from service import adapter, costs
from service.app import create_app as real_create_app

_real_allocate_one = adapter.allocate_one


#: A torque whose solve raises (an injected internal error, for the 500 tests).
FAILING_TORQUE = [0.125, 0.0, 0.0]


def _slow_allocate_one(req: Any, default_model: str) -> dict[str, Any]:
    if list(req.torque) == FAILING_TORQUE:
        raise RuntimeError("injected failure")
    marker = os.environ.get("SLOW_MARKER")
    if marker:
        Path(marker).write_text(str(time.time()))
    time.sleep(float(os.environ.get("SLOW_SOLVE_S", "1.0")))
    return _real_allocate_one(req, default_model)


def create_app() -> FastAPI:
    adapter.allocate_one = _slow_allocate_one
    # A slow solve is a long one: it must take the path of long solves (a solver process), not the
    # event loop, as the real cost estimate would send it there.
    costs.INLINE_S = -1.0
    return real_create_app()
