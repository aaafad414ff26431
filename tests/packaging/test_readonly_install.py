"""The package installed non-editable into a directory nobody may write, as a platform would ship it
(a read-only image layer, a system-wide or shared install, a Nix- or conda-style store): the library
and the service start and answer as the source tree does, whichever kernel cache the process can use
(allocator._compiled.cache_plan, docs/container.md).

The project is built into a wheel and installed (``pip install --target``) once per session. Each case runs a subprocess
in its own mount namespace (``unshare -m``; ``unshare -rm`` for a non-root user) where the install —
and, for the in-memory case, every temporary directory too — is mounted read-only, so that even root
cannot write there; the case skips, saying so, where mount namespaces are not allowed.

Cases: nothing writable at all (the kernels compile in memory, with a warning); the install holding the
kernels compiled at install time (``python -m allocator.solvers``, as ``make install`` and the image
build run it) and only ``/tmp`` writable (they are copied there and loaded, none compiled).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import allocator

ROOT = Path(__file__).resolve().parents[2]
TORQUES = [[1.0, 0.0, 0.0], [0.0, 0.0, 10.0], [0.0, 2.0, -3.0], [0.0, 0.0, 100.0]]
GAZES = [[0.0, 0.0], [15.0, -5.0], [-20.0, 10.0], [0.0, 0.0]]

# What the read-only process runs: the library (one allocation, a batch) and the service's app with
# its start-up (the kernels' warm-up), one batch over HTTP; one JSON line out.
PROBE = textwrap.dedent("""
    import json, logging, sys
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
    import allocator
    from allocator.solvers import kernel_report
    torques, gazes = json.loads(sys.argv[1])
    one = allocator.allocate(torques[1], gaze={"horizontal_deg": gazes[1][0], "vertical_deg": gazes[1][1]})
    batch = allocator.allocate_batch(torques, gazes=gazes)
    from fastapi.testclient import TestClient
    from service.app import create_app
    from service.settings import Settings
    with TestClient(create_app(Settings(api_token=None))) as client:
        r = client.post("/v1/allocate/batch", json={"torques": torques, "gazes_deg": gazes})
    print(json.dumps({"file": allocator.__file__, "one": one.tensions.tolist(), "batch": batch.tensions.tolist(),
                      "status": list(batch.status), "http_status": r.status_code, "http": r.json(),
                      "report": kernel_report()}))
""")


def _unshare_prefix() -> list[str]:
    if shutil.which("unshare") is None:
        pytest.skip("needs util-linux's unshare for a read-only mount namespace")
    prefix = ["unshare", "-m"] if os.geteuid() == 0 else ["unshare", "-rm"]
    probe = subprocess.run([*prefix, "true"], capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.skip(f"mount namespaces are not allowed here ({probe.stderr.strip()})")
    return prefix


@pytest.fixture(scope="session")
def install(tmp_path_factory) -> Path:
    """The project built into a wheel and installed with ``pip install --target`` (no dependencies:
    they are this interpreter's)."""
    base = tmp_path_factory.mktemp("readonly-install")
    src = base / "src"
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for name in ("allocator", "service"):
        shutil.copytree(ROOT / name, src / name, ignore=ignore)
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    site = base / "site"
    # pip builds the wheel (in an isolated build environment, as for any user) and installs it.
    p = subprocess.run([sys.executable, "-m", "pip", "--disable-pip-version-check", "-q", "install", "--no-deps",
                        "--no-compile", "--target", str(site), str(src)], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    assert not list(site.rglob("*.nbi")), "a fresh install holds no kernel cache"
    return site


def _run_read_only(site: Path, *, tmp_writable: bool) -> dict:
    """PROBE in a mount namespace where ``site`` (and, unless ``tmp_writable``, /tmp and /var/tmp) are
    read-only; HOME is the read-only install, no NUMBA_CACHE_DIR or XDG_CACHE_HOME."""
    prefix = _unshare_prefix()
    mounts = [f"mount --bind -o ro {site} {site}"]
    if not tmp_writable:
        mounts += ["mount --bind -o ro /tmp /tmp", "mount --bind -o ro /var/tmp /var/tmp"]
    else:  # a fresh, empty tmpfs, as a container's --tmpfs /tmp
        mounts.insert(0, "mount -t tmpfs tmpfs /tmp")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "XDG_", "PYTHON", "TMP"))}
    env.update(HOME=str(site), PYTHONPATH=str(site), PYTHONDONTWRITEBYTECODE="1")
    script = " && ".join(mounts) + ' && exec "$0" -c "$1" "$2"'
    if tmp_writable:
        # What lives under /tmp and must stay visible over the fresh tmpfs: the install (pytest's
        # tmp_path) and, when the checkout itself is under /tmp (a CI clone), the interpreter's venv.
        keep = [p for p in dict.fromkeys((site, Path(sys.prefix).resolve())) if Path("/tmp") in p.parents]
        save = " && ".join(f"mkdir -p /run/keep{i} && mount --bind {p} /run/keep{i}" for i, p in enumerate(keep))
        back = " && ".join(f"mkdir -p {p} && mount --bind /run/keep{i} {p}" for i, p in enumerate(keep))
        script = (save + " && " if save else "") + script.replace(
            "mount -t tmpfs tmpfs /tmp", "mount -t tmpfs tmpfs /tmp" + (" && " + back if back else ""))
    p = subprocess.run([*prefix, "sh", "-c", script, sys.executable, PROBE, json.dumps([TORQUES, GAZES])],
                       cwd=str(site), env=env, capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr[-3000:]
    out = json.loads(p.stdout.strip().splitlines()[-1])
    out["stderr"] = p.stderr
    assert out["file"].startswith(str(site)), out["file"]  # the install, not the source tree
    return out


def _same_answers(out: dict) -> None:
    want_one = allocator.allocate(TORQUES[1], gaze={"horizontal_deg": GAZES[1][0], "vertical_deg": GAZES[1][1]})
    want = allocator.allocate_batch(TORQUES, gazes=GAZES)
    np.testing.assert_allclose(out["one"], want_one.tensions, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(out["batch"], want.tensions, rtol=1e-12, atol=1e-15)
    assert out["status"] == list(want.status) and "unattainable" in out["status"]
    assert out["http_status"] == 200, out["http"]
    # The service's batch is the library's (tensions N, and the strategy's forces).
    np.testing.assert_allclose(out["http"]["tensions"], want.tensions, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(out["http"]["forces"], want.forces, rtol=1e-9, atol=1e-12)


# Both cases compile (in memory; at install time) and the first also builds the wheel: 10-30 s of CPU
# each on a quiet machine, minutes on a loaded one.
@pytest.mark.timeout(1200)
def test_nothing_writable_compiles_in_memory_with_a_warning_and_answers_the_same(install):
    # The other case compiles into the install on purpose (as `make install` does); run in either order,
    # what matters here is that this process adds nothing.
    before = {(p, p.stat().st_mtime_ns) for p in install.rglob("*.nb[ic]")}
    out = _run_read_only(install, tmp_writable=False)
    _same_answers(out)
    assert "in memory, not cached" in out["report"] and out["report"].startswith("0 loaded from cache"), out["report"]
    # One warning per process (this one, and the service's solver processes started beside it) says
    # why and what to do; the service's start-up line says what happened.
    warnings = {line for line in out["stderr"].splitlines() if "cannot be cached" in line}
    assert len(warnings) == 1, out["stderr"][-3000:]
    (warning,) = warnings
    assert "NUMBA_CACHE_DIR" in warning and "is read-only" in warning and "no writable cache directory" in warning
    assert "compiled kernels ready in" in out["stderr"]
    after = {(p, p.stat().st_mtime_ns) for p in install.rglob("*.nb[ic]")}
    assert after == before, "nothing may be written into the read-only install"


@pytest.mark.timeout(1200)
def test_the_install_time_cache_is_copied_to_tmp_and_loaded_without_compiling(install):
    # The install step (writable, as for make install or the image build) compiles the kernels into
    # the installed package; then the install is read-only and only a fresh /tmp is writable.
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "PYTHON"))}
    p = subprocess.run([sys.executable, "-m", "allocator.solvers"], cwd=str(install),
                       env={**env, "PYTHONPATH": str(install)}, capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr
    assert "cache beside the package" in p.stderr and list(install.rglob("*.nbi")), p.stderr
    out = _run_read_only(install, tmp_writable=True)
    _same_answers(out)
    report = out["report"]
    assert "build-time cache copied to /tmp/eye-alloc-numba-" in report, report
    assert " 0 compiled" in report and not report.startswith("0 loaded"), report
