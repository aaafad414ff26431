"""Container launcher: read the process-level settings from the environment, then exec uvicorn.

The image's CMD runs this file. It replaces itself with ``python -m uvicorn --factory
service.app:create_app ...`` via :func:`os.execv`, so uvicorn keeps this process's PID (PID 1 in the
container) and receives ``docker stop``'s SIGTERM itself; uvicorn then stops accepting connections,
lets in-flight requests finish (at most ``SHUTDOWN_TIMEOUT_S`` seconds) and exits 0.

All environment variables are validated at once by the service's own ``service.settings.Settings``
before anything starts, so a bad value stops the container (exit status 2) with a message naming
the variable. This launcher uses three of them and adds one of its own:

* ``HOST`` -- listen address (the image sets ``0.0.0.0``).
* ``PORT`` -- TCP port (the image sets ``8000``).
* ``WORKERS`` -- worker processes. Unset or empty: the number of CPUs this container may use (CPU
  affinity and the cgroup CPU quota, rounded up), capped at 4 because each worker holds its own copy
  of NumPy, SciPy and the solvers (about 160 MB resident after a first solve). The value chosen is
  exported, so every worker's settings agree with it.
* ``SHUTDOWN_TIMEOUT_S`` -- image-only: seconds uvicorn waits for in-flight requests after SIGTERM,
  > 0 (default 8, below Docker's default 10 s stop grace period); rounded up to whole seconds.

A read-only root filesystem without a tmpfs at /tmp (``docker run --read-only`` alone; podman's
``--read-only-tmpfs=false``) leaves Python no temporary directory: the solver processes' forkserver
needs one for its socket (every long request would fail) and the compiled kernels would compile in
memory in every worker. The engines still mount a private tmpfs at ``/dev/shm`` (64 MB), so then
:func:`ensure_temp_dir` points ``TMPDIR`` at a directory of this uid there (mode 0700), and says so.

The rest (BATCH_LIMIT, BODY_LIMIT_BYTES, DEFAULT_MODEL, API_TOKEN, CORS_ORIGINS, SOLVE_TIMEOUT_S)
are read by the service in each worker.
"""

from __future__ import annotations

import math
import os
import stat
import sys
import tempfile
from pathlib import Path
from typing import NoReturn

APP = "service.app:create_app"
MAX_DEFAULT_WORKERS = 4
DEFAULT_SHUTDOWN_TIMEOUT_S = 8.0


def _fail(message: str) -> NoReturn:
    print(f"serve.py: {message}", file=sys.stderr, flush=True)
    raise SystemExit(2)


def _cgroup_cpu_limit() -> float | None:
    """CPU quota of this cgroup in CPUs (quota / period), or None when unlimited or unknown."""
    v2 = Path("/sys/fs/cgroup/cpu.max")  # cgroup v2: "max 100000" or "<quota> <period>"
    v1_quota = Path("/sys/fs/cgroup/cpu/cpu.cfs_quota_us")  # cgroup v1: -1 means unlimited
    v1_period = Path("/sys/fs/cgroup/cpu/cpu.cfs_period_us")
    try:
        if v2.exists():
            quota, period = v2.read_text().split()[:2]
            return None if quota == "max" else int(quota) / int(period)
        if v1_quota.exists() and v1_period.exists():
            quota_us = int(v1_quota.read_text())
            return None if quota_us <= 0 else quota_us / int(v1_period.read_text())
    except (OSError, ValueError):
        pass
    return None


def usable_cpus() -> int:
    """CPUs this process may run on: affinity mask, further limited by the cgroup quota (rounded up)."""
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    limit = _cgroup_cpu_limit()
    if limit is not None:
        cpus = min(cpus, max(1, math.ceil(limit)))
    return max(1, cpus)


def uvicorn_argv() -> list[str]:
    """The full argv for uvicorn, from the (validated) environment."""
    if not os.environ.get("WORKERS", "").strip():
        os.environ["WORKERS"] = str(min(usable_cpus(), MAX_DEFAULT_WORKERS))
    raw_timeout = os.environ.get("SHUTDOWN_TIMEOUT_S", "").strip()
    try:
        timeout = float(raw_timeout) if raw_timeout else DEFAULT_SHUTDOWN_TIMEOUT_S
    except ValueError:
        timeout = math.nan
    if not (math.isfinite(timeout) and timeout > 0):
        _fail(f"SHUTDOWN_TIMEOUT_S={raw_timeout!r} is invalid: expected a number of seconds > 0")

    from pydantic import ValidationError

    from service.settings import Settings

    from service.settings_errors import describe

    try:
        settings = Settings()
    except ValidationError as exc:
        # One line naming each variable as the user spells it, with its accepted range; secrets hidden.
        problems = describe(exc, Settings)
        _fail(f"invalid environment: {problems}")
    return [
        sys.executable, "-m", "uvicorn", "--factory", APP,
        "--host", settings.host, "--port", str(settings.port), "--workers", str(settings.workers),
        # uvicorn takes whole seconds; round up so a request is never cut shorter than asked.
        "--timeout-graceful-shutdown", str(math.ceil(timeout)),
    ]


def ensure_temp_dir(shm: Path = Path("/dev/shm")) -> str | None:
    """When Python finds no usable temporary directory ($TMPDIR, /tmp, /var/tmp, /usr/tmp, the working
    directory), make ``<shm>/eye-alloc-tmp-<uid>`` (mode 0700, owned by this uid: the kernel cache files
    are pickles, so nobody else may write there) and export it as ``TMPDIR``; returns it, or None when
    a temporary directory was usable already or none can be made."""
    try:
        tempfile.gettempdir()
        return None
    except FileNotFoundError:
        pass
    directory = shm / f"eye-alloc-tmp-{os.getuid()}"
    try:
        directory.mkdir(mode=0o700, exist_ok=True)
        st = directory.lstat()
        if not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid() or st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
            return None
        tempfile.TemporaryFile(dir=directory).close()
    except OSError:
        return None
    os.environ["TMPDIR"] = str(directory)
    tempfile.tempdir = None  # re-read TMPDIR
    return str(directory)


def main() -> None:
    tmp = ensure_temp_dir()
    if tmp is not None:
        print(f"serve.py: no writable temporary directory (read-only root filesystem, no tmpfs at /tmp); "
              f"TMPDIR={tmp} (the engine's /dev/shm tmpfs)", file=sys.stderr, flush=True)
    argv = uvicorn_argv()
    print("serve.py: exec " + " ".join(argv[1:]), file=sys.stderr, flush=True)
    os.execv(argv[0], argv)


if __name__ == "__main__":
    main()
