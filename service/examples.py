"""Request examples for the OpenAPI spec, and their response examples as data.

The response examples are data: ``service/openapi_examples/<endpoint>.json`` (package data), real outputs of these requests
(rounded to 6 significant digits, solve times set to :data:`FIXED_SOLVE_TIME_S`), written by one
generator, ``python -m service.examples`` (the first step of ``make openapi``; the generator is
:mod:`service.examples_generator`, which sits above the app: the routers import this module), and
loaded by the app for its spec. ``tests/service/test_examples_drift.py`` regenerates them and compares, leaving out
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
    "SEQUENCE",
    "RECORDING",
    "MODEL_QUERY",
    "EXAMPLES_DIR",
    "ENDPOINTS",
    "FIXED_SOLVE_TIME_S",
    "response_examples",
    "load_responses",
]

#: The response examples, package data (``service/openapi_examples/<endpoint>.json``), so that every install —
#: editable, a wheel, the image — serves the same spec with its examples.
EXAMPLES_DIR = Path(__file__).resolve().parent / "openapi_examples"
#: Every ``solve_time_s`` in the examples, s: a timing is the machine's, not the example's.
FIXED_SOLVE_TIME_S = 0.0001

#: name → {"summary", "value"} (OpenAPI Example Objects) per endpoint.
ALLOCATE: dict[str, dict[str, Any]] = {
    "elevation": {
        "summary": "1 N·mm of elevation at primary position, nonnegative QP (the strategy a body without one gets)",
        "value": {"torque": [1.0, 0.0, 0.0], "strategy": "nonnegative_qp"},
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
        "value": {"torque": [200.0, 0.0, 0.0], "strategy": "nonnegative_qp",
                  "options": {"upper": {"SR": 1.0}, "weights": {"SO": 2.0}}},
    },
}

BATCH: dict[str, dict[str, Any]] = {
    "three_torques_per_row_gaze": {
        "summary": "Three torques, one gaze each",
        "value": {
            "torques": [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.5, -1.0]],
            "strategy": "nonnegative_qp",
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
            "strategy": "nonnegative_qp",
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
        "value": {"gaze": {"horizontal_deg": 20.0, "vertical_deg": 10.0}, "strategy": "nonnegative_qp"},
    },
    "tissue_only_pseudo_inverse": {
        "summary": "Hold 15° abduction against tissue only, pseudo-inverse",
        "value": {"gaze": {"horizontal_deg": -15.0, "vertical_deg": 0.0}, "physiology": False,
                  "strategy": "pseudo_inverse"},
    },
}

#: POST /v1/allocate/sequence: a ramp of adduction torque at 1 kHz, N·mm.
SEQUENCE: dict[str, dict[str, Any]] = {
    "smoothed": {
        "summary": "A 1 kHz ramp with smoothing, a rate limit and UPAT activation dynamics, causal",
        "value": {"torques": [[0, 0, 2], [0, 0, 4], [0, 0, 6], [0, 0, 8]], "dt_s": 0.001, "strategy": "nonnegative_qp",
                  "temporal": {"smoothing": 1.0, "rate_limit_N_per_s": 200.0, "activation_ms": "upat"}},
    },
}

#: A 10° rightward saccade of a right eye (abduction), 1 kHz, 80 ms; sample values rounded to 0.01°.
_T = [round(0.001 * k, 3) for k in range(80)]
_X = [round(10.0 / (1.0 + 2.718281828 ** (-(t - 0.04) / 0.006)), 2) for t in _T]
RECORDING: dict[str, dict[str, Any]] = {
    "saccade": {
        "summary": "A 10° rightward saccade of a right eye, 80 samples at 1 kHz (physiology and tissue on)",
        "value": {"eye": "right", "strategy": "nonnegative_qp", "times_s": _T, "rightward_deg": _X, "upward_deg": [0.0] * len(_T),
                  "margin_ms": 0.0},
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
    "sequence": ("POST", "/v1/allocate/sequence", SEQUENCE),
    "recording": ("POST", "/v1/recording", RECORDING),
    "model": ("GET", "/v1/model", None),
    "strategies": ("GET", "/v1/strategies", None),
    "health": ("GET", "/healthz", None),
    "ready": ("GET", "/readyz", None),
}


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


if __name__ == "__main__":  # `python -m service.examples` (make openapi): the generator, above the app
    from service.examples_generator import main

    main()
