"""Request examples for the OpenAPI spec, and the generator of their response examples.

The response examples are data: ``service/openapi_examples/<endpoint>.json``, real outputs of these requests
(rounded to 6 significant digits, solve times set to :data:`FIXED_SOLVE_TIME_MS`), written by one
generator, ``python -m service.examples`` (the first step of ``make openapi``), and loaded by the
app for its spec. ``tests/service/test_examples_drift.py`` regenerates them and compares, leaving out
the fields that depend on the machine (:func:`machine_independent`).
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path
from typing import Any

__all__ = [
    "ALLOCATE",
    "BATCH",
    "COMPARE",
    "HOLD",
    "MODEL_QUERY",
    "EXAMPLES_DIR",
    "ENDPOINTS",
    "FIXED_SOLVE_TIME_MS",
    "response_examples",
    "load_responses",
    "generate",
    "machine_independent",
]

#: The response examples, package data (``service/openapi_examples/<endpoint>.json``), so that every install —
#: editable, a wheel, the image — serves the same spec with its examples.
EXAMPLES_DIR = Path(__file__).resolve().parent / "openapi_examples"
#: Every ``solve_time_ms`` in the examples, ms: a timing is the machine's, not the example's.
FIXED_SOLVE_TIME_MS = 0.1

#: name → {"summary", "value"} (OpenAPI Example Objects) per endpoint.
ALLOCATE: dict[str, dict[str, Any]] = {
    "elevation": {
        "summary": "1 N·mm of elevation at primary position (default strategy nonnegative_qp)",
        "value": {"torque": [1.0, 0.0, 0.0]},
    },
    "gaze_min_activation": {
        "summary": "Adduction while looking 20° nasally and 10° up, fewest active muscles",
        "value": {
            "torque": [0.0, 0.0, 2.0],
            "gaze": {"horizontal_deg": 20.0, "vertical_deg": 10.0},
            "strategy": "min_activation",
        },
    },
    "pseudo_inverse_group": {
        "summary": "Pseudo-inverse restricted to the paper's elevation group (negative tensions are reported)",
        "value": {"torque": [1.0, 0.0, 0.0], "strategy": "pseudo_inverse", "options": {"group": "elevation"}},
    },
    "unattainable": {
        "summary": "A torque beyond the muscles' strength: 200 with status unattainable and the residual",
        "value": {"torque": [200.0, 0.0, 0.0], "options": {"upper": {"SR": 1.0}, "weights": {"SO": 2.0}}},
    },
}

BATCH: dict[str, dict[str, Any]] = {
    "three_torques_per_row_gaze": {
        "summary": "Three torques, one gaze each",
        "value": {
            "torques": [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.5, -1.0]],
            "gazes": [
                {"horizontal_deg": 0.0, "vertical_deg": 0.0},
                {"horizontal_deg": 15.0, "vertical_deg": 0.0},
                {"horizontal_deg": -15.0, "vertical_deg": 10.0},
            ],
        },
    },
    "compact_gazes": {
        "summary": "Per-row Fick gazes in the compact [horizontal_deg, vertical_deg] form (best for large batches)",
        "value": {
            "torques": [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]],
            "gazes_deg": [[-20.0, 0.0], [20.0, 0.0]],
            "options": {"backend": "daqp"},
        },
    },
    "left_eye_pseudo_inverse": {
        "summary": "Two torques for a left eye through the redistributed pseudo-inverse",
        "value": {
            "torques": [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0]],
            "eye": "left",
            "strategy": "pseudo_inverse",
            "options": {"redistribute": True},
        },
    },
}

COMPARE: dict[str, dict[str, Any]] = {
    "all_strategies": {
        "summary": "One torque through every strategy (their default options)",
        "value": {"torques": [[1.0, 0.0, 1.0]]},
    },
    "backends": {
        "summary": "Two QP backends and a bounded variant, labelled",
        "value": {
            "torques": [[0.0, 1.0, 0.0]],
            "gaze": {"horizontal_deg": 0.0, "vertical_deg": 20.0},
            "strategies": [
                {"strategy": "nonnegative_qp", "label": "active_set"},
                {"strategy": "nonnegative_qp", "options": {"backend": "osqp"}, "label": "osqp"},
                {"strategy": "nonnegative_qp", "options": {"upper": 0.05}, "label": "weak muscles"},
            ],
        },
    },
}

HOLD: dict[str, dict[str, Any]] = {
    "adducted": {
        "summary": "Hold 20° adduction, 10° up (physiology and tissue on, nonnegative QP)",
        "value": {"gaze": {"horizontal_deg": 20.0, "vertical_deg": 10.0}},
    },
    "tissue_only_pseudo_inverse": {
        "summary": "Hold 15° abduction against tissue only, pseudo-inverse",
        "value": {"gaze": {"horizontal_deg": -15.0, "vertical_deg": 0.0}, "physiology": False,
                  "strategy": "pseudo_inverse"},
    },
}

#: GET /v1/model query of the response example.
MODEL_QUERY: dict[str, Any] = {"horizontal_deg": 10.0, "vertical_deg": 0.0}

#: endpoint name → (method, path, request examples or None for a GET with one example).
ENDPOINTS: dict[str, tuple[str, str, dict[str, dict[str, Any]] | None]] = {
    "allocate": ("POST", "/v1/allocate", ALLOCATE),
    "batch": ("POST", "/v1/allocate/batch", BATCH),
    "compare": ("POST", "/v1/compare", COMPARE),
    "hold": ("POST", "/v1/hold", HOLD),
    "model": ("GET", "/v1/model", None),
    "strategies": ("GET", "/v1/strategies", None),
    "health": ("GET", "/healthz", None),
    "ready": ("GET", "/readyz", None),
}
#: Example key of each GET endpoint's one example.
_GET_KEYS = {"model": "gaze_10_deg_adduction", "strategies": "strategies", "health": "ok", "ready": "ready"}


@lru_cache(maxsize=None)
def load_responses(name: str) -> dict[str, Any]:
    """``service/openapi_examples/<name>.json``: {example key: response body}; ``{}`` before the first
    ``make openapi`` (the spec test then fails for the missing examples)."""
    path = EXAMPLES_DIR / f"{name}.json"
    return json.loads(path.read_text(encoding="utf-8")) if path.exists() else {}


def response_examples(name: str) -> dict[str, dict[str, Any]]:
    """The 200 examples of endpoint ``name`` (a key of :data:`ENDPOINTS`) as OpenAPI Example Objects."""
    method, path, requests = ENDPOINTS[name]
    return {
        key: {"summary": requests[key]["summary"] if requests else f"{method} {path}", "value": value}
        for key, value in load_responses(name).items()
    }


# ---------------------------------------------------------------------------------- generation


def _round(v: Any, digits: int = 6) -> Any:
    if isinstance(v, float):
        return float(f"{v:.{digits}g}")
    if isinstance(v, list):
        return [_round(x, digits) for x in v]
    if isinstance(v, dict):
        return {k: (FIXED_SOLVE_TIME_MS if k == "solve_time_ms" else _round(x, digits)) for k, x in v.items()}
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
        drop = {"solve_time_ms"}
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
