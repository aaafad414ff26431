"""``make audit``: known vulnerabilities in the locked dependencies (``requirements.lock``), by pip-audit.

Runs ``pip-audit -r requirements.lock --no-deps --disable-pip`` (the lock pins every package, so
nothing is resolved or installed) against PyPI's vulnerability service, and prints what it found,
and what it could not check. pip-audit itself prints "No known vulnerabilities found" even when it
could not look a single package up; this wrapper counts the packages actually audited instead.

Exit status:

* 0  every locked package audited, no known vulnerability (beyond the reviewed ignore list);
* 1  known vulnerabilities: each printed with its id, the fixed versions and the package;
* 75 (EX_TEMPFAIL) the audit could not be done, or not completely: the vulnerability service was
  unreachable, or it could not answer for some packages. The message says which. With
  ``AUDIT_UNAVAILABLE_OK=1`` (what ``.ci/run`` sets) this case exits 0 after the same loud warning,
  so that CI without network does not fail, but never reports a clean audit;
* 2  pip-audit failed for another reason (its output is shown).

Reviewed, accepted vulnerabilities go in ``.ci/audit-ignore.txt``, one id per line with a comment
saying why (``GHSA-xxxx-xxxx-xxxx  # not reachable: we never parse untrusted TOML``).

    .venv/bin/python -m tools.audit [--lock requirements.lock] [--service pypi|osv]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
IGNORE_FILE = ROOT / ".ci" / "audit-ignore.txt"
EX_OK, EX_FINDINGS, EX_TOOL, EX_UNAVAILABLE = 0, 1, 2, 75
#: pip-audit's words when it cannot reach the service at all.
_NETWORK = re.compile(
    r"ConnectionError|Max retries exceeded|Name or service not known|Temporary failure in name resolution|"
    r"timed out|Connection refused|Network is unreachable|ProxyError|SSLError", re.I)


@dataclass
class Report:
    """What one pip-audit run established."""

    exit_code: int
    lines: list[str] = field(default_factory=list)


def summarize(returncode: int, report_json: str | None, stderr: str, *, service: str, ignored: list[str]) -> Report:
    """Turn a pip-audit run (its exit status, ``-f json`` output and stderr) into an exit code and lines."""
    if report_json is None or not report_json.strip():
        if _NETWORK.search(stderr):
            reason = next((ln for ln in stderr.splitlines() if _NETWORK.search(ln)), "network error")
            return Report(EX_UNAVAILABLE, [
                f"AUDIT NOT PERFORMED: the {service} vulnerability service could not be reached "
                f"({reason.strip()[:200]}).",
                f"No locked package was checked; run `make audit` again where the {service} service is reachable.",
            ])
        return Report(EX_TOOL, ["pip-audit failed:", *stderr.strip().splitlines()[-20:]])
    data = json.loads(report_json)
    deps = data.get("dependencies", [])
    skipped = [d for d in deps if d.get("skip_reason")]
    audited = [d for d in deps if not d.get("skip_reason")]
    findings = [(d, v) for d in audited for v in d.get("vulns", [])]
    lines = [f"pip-audit ({service} vulnerability service): audited {len(audited)} of {len(deps)} locked packages; "
             f"{len(findings)} known vulnerabilit{'y' if len(findings) == 1 else 'ies'} in "
             f"{len({d['name'] for d, _ in findings})} package(s)"
             + (f"; ignored as reviewed: {', '.join(ignored)}" if ignored else "")]
    for d, v in findings:
        fix = ", ".join(v.get("fix_versions") or []) or "no fixed version yet"
        aliases = ", ".join(v.get("aliases") or [])
        lines.append(f"  {d['name']}=={d['version']}: {v['id']}{f' ({aliases})' if aliases else ''}; fixed in: {fix}")
        desc = (v.get("description") or "").strip().splitlines()
        if desc:
            lines.append(f"      {desc[0][:160]}")
    if findings:
        lines.append("Update the pins in requirements.lock (or, after review, list the id in .ci/audit-ignore.txt "
                     "with the reason).")
        return Report(EX_FINDINGS, lines)
    if skipped:
        reasons: dict[str, int] = {}
        for d in skipped:
            # "Dependency not found on PyPI and could not be audited: anyio (4.16.0)" → drop the package.
            key = d["skip_reason"].split(":")[0]
            reasons[key] = reasons.get(key, 0) + 1
        lines.append(f"AUDIT INCOMPLETE: {len(skipped)} of {len(deps)} locked packages could not be checked, so "
                     "'no known vulnerabilities' covers only the audited ones:")
        lines += [f"  {n} × {why}" for why, n in reasons.items()]
        lines.append("  e.g. " + ", ".join(_pinned(d) for d in skipped[:8])
                     + (" …" if len(skipped) > 8 else ""))
        if not audited:
            lines.append(f"The {service} service answered, but not for these releases (a mirror or proxy that "
                         "does not serve per-release vulnerability data?). Run `make audit` where "
                         "https://pypi.org/pypi/<name>/<version>/json is reachable.")
        return Report(EX_UNAVAILABLE, lines)
    lines.append("audit: OK, no known vulnerabilities in the locked dependencies")
    return Report(EX_OK, lines)


def _pinned(dep: dict) -> str:
    # A skipped entry has no version field; its reason ends with "name (version)".
    version = dep.get("version") or next(iter(re.findall(r"\(([^()]+)\)\s*$", dep["skip_reason"])), "?")
    return f"{dep['name']}=={version}"


def read_ignore(path: Path) -> list[str]:
    if not path.exists():
        return []
    ids = []
    for line in path.read_text().splitlines():
        token = line.split("#", 1)[0].strip()
        if token:
            ids.append(token)
    return ids


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--lock", type=Path, default=ROOT / "requirements.lock")
    p.add_argument("--service", choices=("pypi", "osv"), default=os.environ.get("AUDIT_SERVICE", "pypi"))
    args = p.parse_args(argv)
    ignored = read_ignore(IGNORE_FILE)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "audit.json"
        cmd = [sys.executable, "-m", "pip_audit", "-r", str(args.lock), "--no-deps", "--disable-pip",
               "--progress-spinner", "off", "--desc", "on", "-s", args.service, "-f", "json", "-o", str(out),
               "--timeout", "30"]
        for vuln in ignored:
            cmd += ["--ignore-vuln", vuln]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
        report_json = out.read_text() if out.exists() else None
    report = summarize(proc.returncode, report_json, proc.stderr, service=args.service, ignored=ignored)
    for line in report.lines:
        print(line)
    if report.exit_code == EX_UNAVAILABLE and os.environ.get("AUDIT_UNAVAILABLE_OK") == "1":
        print("WARNING: dependency audit not (fully) performed; AUDIT_UNAVAILABLE_OK=1, so this does not fail the build.")
        return EX_OK
    return report.exit_code


if __name__ == "__main__":
    sys.exit(main())
