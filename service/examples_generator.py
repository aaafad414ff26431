"""The generator of the response examples (``python -m service.examples``, the first step of
``make openapi``): every request example of :mod:`service.examples` run through the app in-process.

It sits above the app (it builds one); the examples themselves sit below the routers that serve them.
"""

from __future__ import annotations

import json
from typing import Any

from .examples import ENDPOINTS, EXAMPLES_DIR, FIXED_SOLVE_TIME_S, MODEL_QUERY

__all__ = ["generate", "machine_independent", "main"]

#: Example key of each GET endpoint's one example.
_GET_KEYS = {"model": "gaze_10_deg_adduction", "strategies": "strategies", "health": "ok", "ready": "ready"}


def _round(v: Any, digits: int = 6) -> Any:
    if isinstance(v, float):
        return float(f"{v:.{digits}g}")
    if isinstance(v, list):
        return [_round(x, digits) for x in v]
    if isinstance(v, dict):
        return {k: (FIXED_SOLVE_TIME_S if k == "solve_time_s" else _round(x, digits)) for k, x in v.items()}
    return v


def _shorten(name: str, body: dict[str, Any]) -> dict[str, Any]:
    # Keep the model example readable: the spec needs its shape, not every bundled source string.
    if name == "model":
        body = dict(body)
        body["sources"] = dict(list(body["sources"].items())[:2])
    return body


def generate(app: Any = None) -> dict[str, dict[str, Any]]:
    """Run every example request through ``app`` (default: a fresh app with default settings)
    in-process; {endpoint name: {example key: rounded response}}."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Starlette's TestClient asks for httpx2; httpx works
        from fastapi.testclient import TestClient

    from .app import create_app
    from .settings import Settings

    client = TestClient(app if app is not None else create_app(Settings(api_token=None)))
    out: dict[str, dict[str, Any]] = {}
    for name, (method, path, requests) in ENDPOINTS.items():
        if requests is None:
            r = client.get(path, params=MODEL_QUERY if name == "model" else None)
            r.raise_for_status()
            out[name] = {_GET_KEYS[name]: _shorten(name, _round(r.json()))}
            continue
        out[name] = {}
        for key, ex in requests.items():
            r = client.post(path, json=ex["value"])
            r.raise_for_status()
            out[name][key] = _round(r.json())
    return out


def machine_independent(name: str, body: Any) -> Any:
    """``body`` without what depends on the machine rather than on the code: timings and the backends
    installed here (the strategies listing's ``backends`` and backend ``choices``, readiness's
    ``backends`` and ``unavailable_backends``)."""
    if isinstance(body, dict):
        drop = {"solve_time_s"}
        if name in ("strategies", "ready"):
            drop |= {"backends", "unavailable_backends"}
        out = {k: machine_independent(name, v) for k, v in body.items() if k not in drop}
        if name == "strategies" and out.get("name") == "backend":
            out.pop("choices", None)
        return out
    if isinstance(body, list):
        return [machine_independent(name, v) for v in body]
    return body


def render(doc: Any) -> str:
    return json.dumps(doc, indent=2, ensure_ascii=False) + "\n"


def main() -> None:
    EXAMPLES_DIR.mkdir(parents=True, exist_ok=True)
    for name, responses in generate().items():
        path = EXAMPLES_DIR / f"{name}.json"
        path.write_text(render(responses), encoding="utf-8")
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
