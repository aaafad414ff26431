"""tools/audit.py's reading of pip-audit's output (no network: canned pip-audit JSON and stderr)."""

from __future__ import annotations

import json

from tools.audit import EX_FINDINGS, EX_OK, EX_TOOL, EX_UNAVAILABLE, read_ignore, summarize


def _run(deps, returncode=0, stderr=""):
    return summarize(returncode, json.dumps({"dependencies": deps, "fixes": []}), stderr, service="pypi", ignored=[])


def test_clean_audit():
    r = _run([{"name": "numpy", "version": "2.3.0", "vulns": []}, {"name": "scipy", "version": "1.16.0", "vulns": []}])
    assert r.exit_code == EX_OK
    assert "audited 2 of 2" in r.lines[0] and r.lines[-1].startswith("audit: OK")


def test_findings_are_listed_and_fail():
    vuln = {"id": "GHSA-aaaa-bbbb-cccc", "fix_versions": ["0.49.1"], "aliases": ["CVE-2025-0001"],
            "description": "Denial of service in multipart parsing.\nMore text."}
    r = _run([{"name": "starlette", "version": "0.40.0", "vulns": [vuln]},
              {"name": "numpy", "version": "2.3.0", "vulns": []}], returncode=1)
    assert r.exit_code == EX_FINDINGS
    text = "\n".join(r.lines)
    assert "1 known vulnerability in 1 package" in text
    assert "starlette==0.40.0: GHSA-aaaa-bbbb-cccc (CVE-2025-0001); fixed in: 0.49.1" in text
    assert "Denial of service" in text and "More text" not in text


def test_packages_the_service_could_not_answer_for_make_the_audit_incomplete_not_clean():
    # What pip-audit reports (and calls "No known vulnerabilities found") when the per-release
    # endpoint is missing: every package skipped.
    deps = [{"name": n, "skip_reason": f"Dependency not found on PyPI and could not be audited: {n} (1.0)"}
            for n in ("anyio", "httpx")]
    r = _run(deps)
    assert r.exit_code == EX_UNAVAILABLE
    text = "\n".join(r.lines)
    assert "audited 0 of 2" in text and "AUDIT INCOMPLETE" in text and "anyio==1.0" in text


def test_partly_skipped_with_findings_still_fails_on_the_findings():
    vuln = {"id": "PYSEC-2024-1", "fix_versions": [], "aliases": []}
    deps = [{"name": "jinja2", "version": "3.0.0", "vulns": [vuln]},
            {"name": "private-pkg", "skip_reason": "Dependency not found on PyPI and could not be audited: x (1)"}]
    r = _run(deps, returncode=1)
    assert r.exit_code == EX_FINDINGS and "no fixed version yet" in "\n".join(r.lines)


def test_unreachable_service_is_said_clearly():
    err = "requests.exceptions.ConnectionError: HTTPSConnectionPool(host='pypi.org'): Max retries exceeded"
    r = summarize(1, None, "Traceback ...\n" + err, service="pypi", ignored=[])
    assert r.exit_code == EX_UNAVAILABLE and r.lines[0].startswith("AUDIT NOT PERFORMED")
    assert "Max retries exceeded" in r.lines[0]


def test_other_tool_failures_are_not_mistaken_for_network_trouble():
    r = summarize(2, None, "error: invalid requirement 'numpy=1'", service="pypi", ignored=[])
    assert r.exit_code == EX_TOOL and "invalid requirement" in "\n".join(r.lines)


def test_ignore_file(tmp_path):
    f = tmp_path / "ignore.txt"
    f.write_text("# header\nGHSA-1111-2222-3333  # not reachable here\n\nPYSEC-2025-9\n")
    assert read_ignore(f) == ["GHSA-1111-2222-3333", "PYSEC-2025-9"]
    assert read_ignore(tmp_path / "missing.txt") == []
