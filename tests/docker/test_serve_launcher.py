"""docker/serve.py: env -> uvicorn argv, worker default from the usable CPUs, typed start-up errors.

The launcher is a plain script copied into the image (not a package module), so it is loaded from its
path. Nothing here starts a server or a container; the image itself is exercised by
docker/smoke-test.sh.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

import pytest

SERVE_PY = Path(__file__).resolve().parents[2] / "docker" / "serve.py"
ENV_VARS = ("HOST", "PORT", "WORKERS", "SHUTDOWN_TIMEOUT_S", "BATCH_LIMIT", "API_TOKEN", "DEFAULT_MODEL")


@pytest.fixture()
def serve(monkeypatch):
    for name in ENV_VARS:
        monkeypatch.delenv(name, raising=False)
    spec = importlib.util.spec_from_file_location("docker_serve", SERVE_PY)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _opt(argv: list[str], flag: str) -> str:
    return argv[argv.index(flag) + 1]


def test_argv_execs_uvicorn_factory_with_env_values(serve, monkeypatch):
    monkeypatch.setenv("HOST", "0.0.0.0")
    monkeypatch.setenv("PORT", "8123")
    monkeypatch.setenv("WORKERS", "3")
    monkeypatch.setenv("SHUTDOWN_TIMEOUT_S", "2.5")
    argv = serve.uvicorn_argv()
    assert argv[:5] == [sys.executable, "-m", "uvicorn", "--factory", "service.app:create_app"]
    assert _opt(argv, "--host") == "0.0.0.0"
    assert _opt(argv, "--port") == "8123"
    assert _opt(argv, "--workers") == "3"
    # rounded up: never cut in-flight requests shorter than asked
    assert _opt(argv, "--timeout-graceful-shutdown") == "3"


def test_workers_default_is_usable_cpus_capped_and_exported(serve, monkeypatch):
    monkeypatch.setattr(serve, "usable_cpus", lambda: 16)
    argv = serve.uvicorn_argv()
    assert _opt(argv, "--workers") == str(serve.MAX_DEFAULT_WORKERS)
    assert os.environ["WORKERS"] == str(serve.MAX_DEFAULT_WORKERS)


def test_workers_default_follows_a_small_cpu_quota(serve, monkeypatch):
    monkeypatch.setattr(serve, "_cgroup_cpu_limit", lambda: 1.5)  # e.g. --cpus 1.5 -> 2 workers
    monkeypatch.setattr(serve.os, "sched_getaffinity", lambda pid: set(range(8)))
    assert serve.usable_cpus() == 2
    monkeypatch.setattr(serve, "_cgroup_cpu_limit", lambda: 0.25)
    assert serve.usable_cpus() == 1
    monkeypatch.setattr(serve, "_cgroup_cpu_limit", lambda: None)
    assert serve.usable_cpus() == 8


def test_cgroup_v2_cpu_max_is_parsed(serve, monkeypatch, tmp_path):
    cpu_max = tmp_path / "cpu.max"
    real_path = serve.Path

    def fake_path(p):
        return cpu_max if p == "/sys/fs/cgroup/cpu.max" else real_path(tmp_path / "absent")

    monkeypatch.setattr(serve, "Path", fake_path)
    cpu_max.write_text("200000 100000\n")
    assert serve._cgroup_cpu_limit() == pytest.approx(2.0)
    cpu_max.write_text("max 100000\n")
    assert serve._cgroup_cpu_limit() is None


@pytest.mark.parametrize(
    ("name", "value", "shown"),
    [("PORT", "http", "PORT='http'"), ("WORKERS", "0", "WORKERS='0'"), ("SHUTDOWN_TIMEOUT_S", "-1", "SHUTDOWN_TIMEOUT_S")],
)
def test_bad_value_exits_2_naming_the_variable(serve, monkeypatch, capsys, name, value, shown):
    monkeypatch.setenv(name, value)
    with pytest.raises(SystemExit) as exc:
        serve.uvicorn_argv()
    assert exc.value.code == 2
    assert shown in capsys.readouterr().err


def test_other_service_variables_are_validated_before_start(serve, monkeypatch, capsys):
    monkeypatch.setenv("BATCH_LIMIT", "lots")
    with pytest.raises(SystemExit):
        serve.uvicorn_argv()
    assert "BATCH_LIMIT='lots'" in capsys.readouterr().err


def test_no_temporary_directory_points_tmpdir_at_a_private_dir_in_dev_shm(serve, monkeypatch, tmp_path):
    """A read-only root without a tmpfs at /tmp: TMPDIR becomes <shm>/eye-alloc-tmp-<uid>, 0700, owned by
    this uid (the forkserver's socket and the kernel cache go there); with a usable one, nothing changes."""
    import stat
    import tempfile

    # setenv, not delenv: monkeypatch restores only what it recorded, and ensure_temp_dir sets TMPDIR
    # itself (left behind, it would send every later subprocess's temporary files into tmp_path).
    monkeypatch.setenv("TMPDIR", "")  # empty: ignored by tempfile
    monkeypatch.setattr(tempfile, "tempdir", None)
    assert serve.ensure_temp_dir(tmp_path) is None  # this machine has a usable temporary directory
    assert os.environ["TMPDIR"] == ""

    def none_usable() -> str:
        raise FileNotFoundError(2, "No usable temporary directory found")

    monkeypatch.setattr(tempfile, "gettempdir", none_usable)
    got = serve.ensure_temp_dir(tmp_path)
    want = tmp_path / f"eye-alloc-tmp-{os.getuid()}"
    assert got == str(want) and os.environ["TMPDIR"] == str(want)
    assert stat.S_IMODE(want.stat().st_mode) == 0o700 and want.stat().st_uid == os.getuid()

    # A directory of that name that others may write is not used (the cache files are pickles).
    monkeypatch.setenv("TMPDIR", "")
    want.chmod(0o777)
    assert serve.ensure_temp_dir(tmp_path) is None and os.environ["TMPDIR"] == ""
