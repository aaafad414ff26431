"""The pinned npm tools of the client and spec-lint tests: ``python -m tools.npm_tools`` installs them.

``tools/npm/package.json`` pins each tool (Redocly CLI, openapi-typescript, openapi-fetch, TypeScript)
and ``tools/npm/package-lock.json`` everything they pull in; :func:`ensure` runs ``npm ci`` from the
npm registry into ``.cache/npm-tools`` (or ``$NPM_TOOLS_DIR``) once per lock file, so a test run that
finds them installed spends no time on it. ``.ci/run`` installs them before ``make test``; the tests
skip, saying why, where node or npm is missing (and fail instead when ``REQUIRE_NODE_TOOLS=1``).
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

__all__ = ["NPM_DIR", "install_dir", "missing", "ensure", "NodeToolsUnavailable"]

ROOT = Path(__file__).resolve().parent.parent
NPM_DIR = ROOT / "tools" / "npm"


class NodeToolsUnavailable(RuntimeError):
    """node/npm are missing, or ``npm ci`` failed (no registry): the reason, in words."""


def install_dir() -> Path:
    return Path(os.environ.get("NPM_TOOLS_DIR") or ROOT / ".cache" / "npm-tools")


def missing() -> str | None:
    """Why the tools cannot be installed here (None: node and npm are on PATH)."""
    gone = [t for t in ("node", "npm") if shutil.which(t) is None]
    if gone:
        return f"{' and '.join(gone)} not found on PATH (Debian: apt-get install nodejs npm)"
    return None


def _stamp() -> str:
    return hashlib.sha256((NPM_DIR / "package-lock.json").read_bytes()).hexdigest()


#: npm's error codes for a registry it cannot reach (no network, no DNS, a firewall, a proxy).
_NETWORK_CODES = ("ECONNREFUSED", "ENOTFOUND", "ETIMEDOUT", "EAI_AGAIN", "ECONNRESET", "ENETUNREACH",
                  "EHOSTUNREACH", "UNABLE_TO_GET_ISSUER_CERT_LOCALLY", "SELF_SIGNED_CERT_IN_CHAIN")


def failure_reason(returncode: int, stderr: str) -> str:
    """``npm ci``'s failure in one sentence: an unreachable registry named as such (with npm's error
    code and the registry), otherwise npm's own error lines without the JavaScript stack."""
    code = re.search(r"\bcode:? '?([A-Z_]+)'?", stderr)
    if code and code.group(1) in _NETWORK_CODES:
        registry = os.environ.get("npm_config_registry") or os.environ.get("NPM_CONFIG_REGISTRY") or \
            "https://registry.npmjs.org/"
        return (f"the npm registry ({registry}) is not reachable from this machine ({code.group(1)}); install "
                "the pinned tools where it is (`make npm-tools`) or point npm at a mirror")
    lines = [ln.removeprefix("npm error").strip() for ln in stderr.splitlines()]
    lines = [ln for ln in lines if ln and not ln.startswith("at ") and not ln.startswith("A complete log")]
    return f"npm ci failed ({returncode}): {' '.join(lines)[:600]}"


def ensure(timeout_s: float = 600.0) -> Path:
    """The ``node_modules/.bin`` of the pinned tools, installed with ``npm ci`` when not yet (or when
    the lock file changed). Raises :class:`NodeToolsUnavailable` with the reason."""
    why = missing()
    if why:
        raise NodeToolsUnavailable(why)
    target = install_dir()
    stamp = target / ".installed-lock"
    bin_dir = target / "node_modules" / ".bin"
    if stamp.exists() and stamp.read_text() == _stamp() and bin_dir.is_dir():
        return bin_dir
    target.mkdir(parents=True, exist_ok=True)
    for name in ("package.json", "package-lock.json"):
        shutil.copyfile(NPM_DIR / name, target / name)
    try:
        run = subprocess.run(["npm", "ci", "--no-audit", "--no-fund", "--loglevel=error"], cwd=target,
                             capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired as exc:
        raise NodeToolsUnavailable(f"npm ci took longer than {timeout_s:g} s") from exc
    if run.returncode != 0:
        raise NodeToolsUnavailable(failure_reason(run.returncode, run.stderr))
    stamp.write_text(_stamp())
    return bin_dir


def main() -> int:
    try:
        print(f"npm tools ready in {ensure()}")
    except NodeToolsUnavailable as exc:
        print(f"npm tools not installed: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
