"""Request examples for the OpenAPI spec, and the generator of their response examples.

The response examples in :mod:`service.example_responses` are real outputs of these requests
(rounded to 6 significant digits); ``tests/service`` checks that they still match what the app
returns. Regenerate them after a change to the library's numbers with::

    .venv/bin/python -m service.examples
"""

from __future__ import annotations

import pprint
from pathlib import Path
from typing import Any

__all__ = ["ALLOCATE", "BATCH", "COMPARE", "MODEL_QUERY", "response_examples"]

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
        "summary": "One torque through all three strategies (their default options)",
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

#: GET /v1/model query of the response example.
MODEL_QUERY: dict[str, Any] = {"horizontal_deg": 10.0, "vertical_deg": 0.0}


def response_examples(name: str) -> dict[str, dict[str, Any]]:
    """The 200 examples of endpoint ``name`` (``allocate``, ``batch``, ``compare``, ``model``,
    ``strategies``, ``health``, ``ready``) as OpenAPI Example Objects."""
    from .example_responses import RESPONSES

    requests = {"allocate": ALLOCATE, "batch": BATCH, "compare": COMPARE}.get(name)
    paths = {"model": "/v1/model", "strategies": "/v1/strategies", "health": "/healthz", "ready": "/readyz"}
    out = {}
    for key, value in RESPONSES[name].items():
        summary = requests[key]["summary"] if requests else f"GET {paths[name]}"
        out[key] = {"summary": summary, "value": value}
    return out


# ---------------------------------------------------------------------------------- generation


def _round(v: Any, digits: int = 6) -> Any:
    if isinstance(v, float):
        return float(f"{v:.{digits}g}")
    if isinstance(v, list):
        return [_round(x, digits) for x in v]
    if isinstance(v, dict):
        return {k: _round(x, digits) for k, x in v.items()}
    return v


def _shorten(name: str, body: dict[str, Any]) -> dict[str, Any]:
    # Keep the model example readable: the spec needs its shape, not every bundled source string.
    if name == "model":
        body = dict(body)
        body["sources"] = dict(list(body["sources"].items())[:2])
    return body


def generate() -> dict[str, dict[str, Any]]:
    """Run every request example through the app in-process and collect the rounded responses."""
    from fastapi.testclient import TestClient

    from .app import create_app
    from .settings import Settings

    client = TestClient(create_app(Settings(api_token=None)))
    out: dict[str, dict[str, Any]] = {}
    for name, path, examples in (("allocate", "/v1/allocate", ALLOCATE), ("batch", "/v1/allocate/batch", BATCH),
                                 ("compare", "/v1/compare", COMPARE)):
        out[name] = {}
        for key, ex in examples.items():
            r = client.post(path, json=ex["value"])
            r.raise_for_status()
            out[name][key] = _round(r.json())
    r = client.get("/v1/model", params=MODEL_QUERY)
    r.raise_for_status()
    out["model"] = {"gaze_10_deg_adduction": _shorten("model", _round(r.json()))}
    r = client.get("/v1/strategies")
    r.raise_for_status()
    out["strategies"] = {"strategies": r.json()}
    out["health"] = {"ok": client.get("/healthz").json()}
    out["ready"] = {"ready": client.get("/readyz").json()}
    return out


def main() -> None:
    target = Path(__file__).with_name("example_responses.py")
    text = (
        '"""Response examples for the OpenAPI spec: real outputs of the requests in service.examples,\n'
        'rounded to 6 significant digits. Generated by `python -m service.examples`; do not edit."""\n\n'
        "# fmt: off\nRESPONSES = " + pprint.pformat(generate(), width=120, sort_dicts=False) + "\n"
    )
    target.write_text(text)
    print(f"wrote {target}")


if __name__ == "__main__":
    main()
