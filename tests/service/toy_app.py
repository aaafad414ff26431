"""The real app with the test-only strategy registered, for uvicorn:
``uvicorn tests.service.toy_app:create_app --factory`` (a separate process, so nothing leaks)."""

from __future__ import annotations

from fastapi import FastAPI

from allocator.formulations import register_strategy
from service.app import create_app as real_create_app

from .toy_strategy import ToyMinNorm


def create_app() -> FastAPI:
    register_strategy(ToyMinNorm, replace=True)
    return real_create_app()
