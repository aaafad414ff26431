"""What the compiled (numba) kernels share: their compile options and input layout.

Kernels: the engine's row solve (:mod:`.formulations._qp_kernel`), the result's diagnostics
(:mod:`.formulations._diagnostics`) and G(gaze) (:mod:`._moment_kernel`). Each is compiled for one
signature — C-contiguous, read-only float64 inputs — so a machine compiles it once whatever arrays the
caller has, and later processes load it from numba's on-disk cache.

Where that cache lives is decided here, once per process, before any kernel is decorated
(:func:`cache_plan`; docs/container.md). numba loads a cache only from a directory it may write, and
raises at decoration time when it finds none — which is what broke read-only installs and arbitrary
uids. So, in order:

1. ``NUMBA_CACHE_DIR`` set and writable: numba's own choice, used as is (``"numba_cache_dir"``).
2. The package's own ``__pycache__`` writable (a source tree, ``make install``, a user's
   ``pip install``): numba's default, next to the sources (``"in_tree"``).
3. Otherwise (a read-only image, a system-wide or shared install, another uid) the first writable of
   ``$XDG_CACHE_HOME/eye-alloc/numba`` (``~/.cache/…``) and a private directory in the temporary
   directory (a tmpfs in a container): the kernels compiled at build/install time — numba's index and
   data files in the package's ``__pycache__`` — are copied there (about 0.5 MB) and ``NUMBA_CACHE_DIR``
   points at it (``"copied"``). numba's index is keyed on each source file's content hash, the Python
   version and the CPU, not on its path, so the copy stays valid; on another CPU numba compiles again
   into the copy.
4. Nothing writable: the kernels compile in memory in each process (``"in_memory"``, about 10–30 s),
   with a warning — never an exception.

Cases 1 and 3 also seed a directory that lacks the build-time files, so a fresh writable cache directory
starts from them instead of compiling.
"""

from __future__ import annotations

import hashlib
import logging
import os
import shutil
import stat
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["JIT", "INLINE", "CachePlan", "cache_plan", "component_major", "readonly"]

log = logging.getLogger("allocator")

#: The installed package: its ``__pycache__`` directories hold the build-time kernel cache.
#: Not resolved: numba names cache sub-directories after the path the module was imported from.
PACKAGE_DIR = Path(os.path.abspath(os.path.dirname(__file__)))
#: numba's cache files: one index (``.nbi``) and one data file (``.nbc``) per compiled signature.
CACHE_SUFFIXES = (".nbi", ".nbc")


@dataclass(frozen=True)
class CachePlan:
    """Where this process's kernels are cached. ``mode``: ``numba_cache_dir`` | ``in_tree`` |
    ``copied`` | ``in_memory``; ``directory``: the cache directory (the package's own for ``in_tree``,
    ``None`` in memory); ``seeded``: build-time files copied there now; ``seconds``: the cost of deciding
    and copying; ``reason``: why, in words, for the log."""

    mode: str
    directory: str | None
    seeded: int
    seconds: float
    reason: str

    @property
    def cache(self) -> bool:
        return self.mode != "in_memory"

    def describe(self) -> str:
        """One phrase for the start-up log line."""
        if self.mode == "in_memory":
            return f"in memory, not cached: {self.reason}"
        where = {"numba_cache_dir": "cache in NUMBA_CACHE_DIR", "in_tree": "cache beside the package in",
                 "copied": "build-time cache copied to"}[self.mode]
        seeded = f", {self.seeded} files copied in {self.seconds * 1e3:.0f} ms" if self.seeded else ""
        return f"{where} {self.directory}{seeded}"


def _writable(directory: Path) -> bool:
    """numba's own test (numba.core.caching._CacheLocator.ensure_cache_path): the directory exists or
    can be made, and a file can be created in it. ``os.access`` is not enough: root on a read-only
    mount, or a directory made read-only by a bind mount, passes it."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=directory).close()
        return True
    except OSError:
        return False


def _private_dir(directory: Path) -> bool:
    """``directory`` exists or is made with mode 0700, belongs to this uid and nobody else may write to
    it: numba's cache files are pickles, so a directory another user can write (a shared /tmp) would let
    them run code in this process."""
    try:
        directory.mkdir(mode=0o700, parents=True, exist_ok=True)
        st = directory.lstat()
    except OSError:
        return False
    if not stat.S_ISDIR(st.st_mode) or (hasattr(os, "getuid") and st.st_uid != os.getuid()):
        return False
    return not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH) and _writable(directory)


def _numba_subpath(source_dir: Path) -> str:
    """The sub-directory numba's ``UserProvidedCacheLocator`` uses in ``NUMBA_CACHE_DIR`` for the
    sources in ``source_dir`` (numba.core.caching._CacheLocator.get_suitable_cache_subpath)."""
    path = os.path.abspath(source_dir)
    return "_".join([os.path.split(path)[-1], hashlib.sha1(path.encode()).hexdigest()])


def _seed(cache_dir: Path) -> int:
    """Copy the package's build-time cache files into ``cache_dir`` where numba will look for them;
    a file already there is kept unless the build-time one is newer. Returns the number copied."""
    copied = 0
    for index in PACKAGE_DIR.rglob("__pycache__/*.nb[ic]"):
        if index.suffix not in CACHE_SUFFIXES:
            continue
        target_dir = cache_dir / _numba_subpath(index.parent.parent)
        target = target_dir / index.name
        try:
            if target.exists() and target.stat().st_mtime >= index.stat().st_mtime:
                continue
            target_dir.mkdir(parents=True, exist_ok=True)
            # Through a temporary name and a rename: a worker starting beside this one never reads
            # half a file.
            tmp = target_dir / f".{index.name}.{os.getpid()}.tmp"
            shutil.copy2(index, tmp)
            os.replace(tmp, target)
            copied += 1
        except OSError:
            continue
    return copied


def _candidates() -> list[Path]:
    """Writable cache directories to try when the package's own is not: the user's cache directory,
    then a private directory in the temporary directory (a tmpfs in a hardened container)."""
    out = []
    xdg = os.environ.get("XDG_CACHE_HOME", "").strip()
    base = Path(xdg) if xdg and os.path.isabs(xdg) else Path(os.path.expanduser("~")) / ".cache"
    if base.is_absolute():
        out.append(base / "eye-alloc" / "numba")
    uid = os.getuid() if hasattr(os, "getuid") else "user"
    try:
        tmp = tempfile.gettempdir()  # raises when no candidate is writable
    except OSError:
        return out
    if os.path.abspath(tmp) != os.path.abspath(os.getcwd()):  # tempfile's last resort: not a cache
        out.append(Path(tmp) / f"eye-alloc-numba-{uid}")
    return out


def _plan() -> CachePlan:
    from numba.core import config

    t0 = time.perf_counter()
    env_dir = os.environ.get("NUMBA_CACHE_DIR", "").strip()
    if env_dir:
        if _writable(Path(env_dir)):
            seeded = _seed(Path(env_dir))
            return CachePlan("numba_cache_dir", env_dir, seeded, time.perf_counter() - t0, "NUMBA_CACHE_DIR")
        reason = f"NUMBA_CACHE_DIR={env_dir} is not writable"
    else:
        reason = "no NUMBA_CACHE_DIR"
    if _writable(PACKAGE_DIR / "__pycache__"):
        if env_dir:  # numba would try the unwritable directory first and then fall back here itself
            os.environ.pop("NUMBA_CACHE_DIR")
            config.reload_config()
        return CachePlan("in_tree", str(PACKAGE_DIR), 0, time.perf_counter() - t0, reason)
    reason += f"; {PACKAGE_DIR} is read-only"
    for directory in _candidates():
        if _private_dir(directory):
            seeded = _seed(directory)
            # The environment rather than numba.config alone: numba re-reads its configuration from
            # the environment before each compile, and processes started from this one inherit it.
            os.environ["NUMBA_CACHE_DIR"] = str(directory)
            config.reload_config()
            return CachePlan("copied", str(directory), seeded, time.perf_counter() - t0, reason)
    reason += "; no writable cache directory ($XDG_CACHE_HOME, ~/.cache, $TMPDIR, /tmp)"
    return CachePlan("in_memory", None, 0, time.perf_counter() - t0, reason)


_PLAN: CachePlan | None = None


def cache_plan() -> CachePlan:
    """This process's :class:`CachePlan` (decided on first call, before any kernel is decorated)."""
    global _PLAN
    if _PLAN is None:
        _PLAN = _plan()
        if _PLAN.mode == "in_memory":
            log.warning("allocator: compiled kernels cannot be cached (%s): each process compiles them "
                        "in memory (10-30 s); set NUMBA_CACHE_DIR to a writable directory", _PLAN.reason)
        else:
            log.info("allocator: %s", _PLAN.describe())
    return _PLAN


def _options() -> dict:
    """``cache``: compiled once per machine, unless no cache directory can be written
    (:func:`cache_plan`); ``nogil``: chunks may run on threads; ``error_model``
    numpy: a division by zero gives inf/nan (the kernels test for them), no exception check.

    ``_nrt=False``: the kernels allocate nothing — their callers pass every output and scratch array —
    so numba's reference counting of arrays is switched off. With it on, every array a row touches is
    reference-counted on every row (atomic updates the compiler cannot prune across the row loop):
    measured 2× the whole per-row solve. It is numba's own (underscored) target option; a numba
    without it compiles the same kernels with reference counting, only slower."""
    from numba.core.cpu import CPUTargetOptions

    opts = dict(cache=cache_plan().cache, nogil=True, error_model="numpy")
    if hasattr(CPUTargetOptions, "_nrt"):
        opts["_nrt"] = False
    return opts


#: Options of every kernel entry point.
JIT = _options()
#: Options of the kernels' helpers, inlined into their callers' row loops.
INLINE = dict(JIT, inline="always")


def component_major(G: np.ndarray) -> np.ndarray:
    """G (M, 3, n) as the read-only (3, n, M) array the kernels index (``G[a, i, k]``): a view, with
    no copy, of the component-major block :meth:`allocator.EyeModel.moment_matrix` returns."""
    return readonly(np.transpose(G, (1, 2, 0)))


def readonly(x) -> np.ndarray:
    """x as a C-contiguous float64 array marked read-only (a view when it is one already, else a
    copy): every input of a kernel has that one type, so each kernel is compiled for one signature."""
    a = np.ascontiguousarray(x, dtype=np.float64)
    if a.flags.writeable:
        a = a.view()
        a.flags.writeable = False
    return a
