"""The checked-in spec passes openapi-spec-validator and Redocly's recommended rules with no error; the
warnings kept are exactly those listed in docs/clients.md ("Spec lint"), so a new one fails here."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest
from openapi_spec_validator import validate
from openapi_spec_validator.readers import read_from_filename

from tools import npm_tools

SPEC = Path(__file__).resolve().parents[2] / "openapi" / "openapi.json"

#: (rule, where) of each Redocly warning we keep, and why (docs/clients.md says the same).
KEPT_WARNINGS = {
    # The health checks take no input, so no 4xx answer is possible; /readyz answers 503 when not ready.
    ("operation-4xx-response", "#/paths/~1healthz/get/responses"),
    ("operation-4xx-response", "#/paths/~1readyz/get/responses"),
}


def test_openapi_spec_validator_accepts_the_spec():
    spec, _ = read_from_filename(str(SPEC))
    validate(spec)  # raises with the first problem


@pytest.fixture(scope="module")
def node_tools() -> Path:
    try:
        return npm_tools.ensure()
    except npm_tools.NodeToolsUnavailable as exc:
        if os.environ.get("REQUIRE_NODE_TOOLS") == "1":
            pytest.fail(f"REQUIRE_NODE_TOOLS=1 but the npm tools are unavailable: {exc}")
        pytest.skip(f"Redocly lint not run: {exc}")


def test_redocly_recommended_rules_no_errors_and_only_the_kept_warnings(node_tools):
    run = subprocess.run(
        [str(node_tools / "redocly"), "lint", "--extends", "recommended", "--format", "json", str(SPEC)],
        capture_output=True, text=True, timeout=120, env={**os.environ, "REDOCLY_TELEMETRY": "off",
                                                          "REDOCLY_SUPPRESS_UPDATE_NOTICE": "true"},
    )
    report = json.loads(run.stdout)
    problems = {(p["ruleId"], p["severity"], p["location"][0].get("pointer", "")) for p in report["problems"]}
    errors = sorted(p for p in problems if p[1] == "error")
    assert not errors and report["totals"]["errors"] == 0, errors
    warnings = {(rule, where) for rule, severity, where in problems if severity == "warn"}
    assert warnings <= KEPT_WARNINGS, f"new Redocly warnings (fix them, or keep and document them): {warnings - KEPT_WARNINGS}"
