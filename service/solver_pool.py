"""Solver processes that can be stopped: long solves run here so that a timed-out one stops using CPU.

A Python thread cannot be interrupted, so a solve abandoned after SOLVE_TIMEOUT_S in a thread would
keep a core busy until it ends (minutes, for a MILP over many rows). A process can be killed: each
long solve is sent to an idle solver process (``multiprocessing`` forkserver children, with the
library already imported), and on timeout that process gets SIGKILL, which frees the core at once,
and is replaced by a fresh one on the next request.

Memory: each job carries a cap on the process's address space (``RLIMIT_AS``, set to its size after
start-up plus the job's limit, SOLVER_MEMORY_LIMIT_BYTES), so a solve that needs more than its
estimate fails with ``MemoryError`` inside its own process — answered as a clean error
(:class:`SolveOutOfMemory`) — instead of driving the host into the OOM killer. A process whose
resident set is more than :data:`RECYCLE_BYTES` above its start-up size after a job (numpy's and glibc's freed memory
is not always returned to the system) or that ran out of memory is replaced, so the server's memory
returns to where it was after a big request.

Solver processes are shared by every app in the OS process (one uvicorn worker has one app; tests
create many) and are daemonic, so they end with their parent. Their standard output goes to
/dev/null: some native solvers (HiGHS) print progress to file descriptor 1, which is the server's
log stream.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import pickle
import signal
import threading
import time
import traceback
from collections.abc import Callable
from multiprocessing.connection import Connection
from typing import Any

__all__ = ["SolverPool", "SolveKilled", "SolveOutOfMemory", "WorkerCrashed", "POOL", "RECYCLE_BYTES"]

log = logging.getLogger("service.solver_pool")

#: Modules imported once by the forkserver, so that a new solver process starts in milliseconds
#: (``service._preload`` also loads the compiled kernels there: every child inherits them).
PRELOAD = ["numpy", "scipy.optimize", "allocator", "service.adapter", "service._preload"]
#: Idle solver processes kept for reuse.
MAX_IDLE = 4
#: A solver process whose resident set is more than this above its start-up size after a job is replaced, bytes.
RECYCLE_BYTES = 48 << 20
#: Signals by which native code ends a process whose allocation failed under RLIMIT_AS (measured: a
#: 100 000-row batch under a 64 MiB cap died by SIGILL, Rust's abort, while its answer was serialised).
ALLOCATION_FAILURE_SIGNALS = (signal.SIGILL, signal.SIGABRT, signal.SIGSEGV, signal.SIGBUS)


class SolveKilled(Exception):
    """The solve ran past its deadline and its process was killed."""


class SolveOutOfMemory(Exception):
    """The solve hit its process's address-space cap; the process was replaced. ``args[0]`` is the cap,
    bytes; ``args[1]``, when present, the signal that ended the process: native code (Rust's orjson,
    pydantic-core and Clarabel; C libraries) does not raise ``MemoryError`` when an allocation fails
    under the cap, it aborts (SIGILL from Rust's abort, SIGABRT, SIGSEGV, SIGBUS)."""


class WorkerCrashed(RuntimeError):
    """The solver process died or raised something that cannot be sent back (the text is its traceback)."""


def _rebuild(cls: type[BaseException], args: tuple[Any, ...], state: dict[str, Any]) -> BaseException:
    # The library's typed errors take (field, message, choices) but keep only (message,) in args, so the
    # default exception pickling cannot rebuild them; their attributes are carried separately.
    exc = cls.__new__(cls)
    BaseException.__init__(exc, *args)
    exc.__dict__.update(state)
    return exc


def _status_bytes(key: str) -> int:
    """A ``/proc/self/status`` size (VmRSS, VmSize) in bytes; 0 where there is no /proc."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def _cap_address_space(base: int, limit: int | None) -> None:
    """Soft RLIMIT_AS = the size after start-up + ``limit`` (no cap for ``None``); the hard limit is left
    alone, so the next job may raise the soft one again."""
    try:
        import resource

        _soft, hard = resource.getrlimit(resource.RLIMIT_AS)
        want = resource.RLIM_INFINITY if limit is None else base + limit
        if hard != resource.RLIM_INFINITY and (want == resource.RLIM_INFINITY or want > hard):
            want = hard
        resource.setrlimit(resource.RLIMIT_AS, (want, hard))
    except (ImportError, ValueError, OSError):  # not Linux/Unix: no cap (the estimate still gates)
        pass


def _serve(conn: Connection) -> None:
    """Solver process main loop: receive ``(fn, args, memory_limit)``, send back ``("ok", value, rss
    growth)`` or the exception."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)  # one core per solve: MAX_CONCURRENT_SOLVES of them share the machine
    except Exception:  # noqa: BLE001 - an optimisation only
        pass
    from ._memory import fix_mmap_threshold

    fix_mmap_threshold()
    base_size, base_rss = _status_bytes("VmSize"), _status_bytes("VmRSS")
    while True:
        try:
            fn, args, memory_limit = conn.recv()
        except (EOFError, OSError):
            return
        _cap_address_space(base_size, memory_limit)
        try:
            out: tuple[Any, ...] = ("ok", fn(*args))
        except MemoryError:
            out = ("memory",)
        except BaseException as exc:  # noqa: BLE001 - everything goes back to the parent
            try:
                payload = (type(exc), exc.args, dict(exc.__dict__))
                pickle.loads(pickle.dumps(payload))
                out = ("raise", *payload)
            except Exception:  # noqa: BLE001
                out = ("crash", "".join(traceback.format_exception(exc)))
        _cap_address_space(base_size, None)  # sending a large answer must not fail on the cap
        try:
            data = pickle.dumps(out)
        except Exception:  # noqa: BLE001 - an answer that cannot be pickled is a crash report
            data = pickle.dumps(("crash", "".join(traceback.format_exc())))
        # Growth since start-up with the pickled answer held (the largest moment of the job's aftermath).
        grown = _status_bytes("VmRSS") - base_rss
        try:
            conn.send_bytes(pickle.dumps(grown) + data)
        except (BrokenPipeError, OSError):
            return
        del data, out


class _Worker:
    def __init__(self, ctx: Any) -> None:
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_serve, args=(child,), daemon=True, name="eye-alloc-solver")
        self.process.start()
        child.close()

    def kill(self) -> None:
        self.process.kill()
        self.process.join(timeout=5)
        self.conn.close()


class SolverPool:
    """Run ``fn(*args)`` in a solver process with a deadline (blocking; call it from a thread)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._idle: list[_Worker] = []
        self._ctx: Any = None
        #: Processes killed on timeout so far, and replaced after a job (a count for tests and logs).
        self.killed = 0
        self.recycled = 0

    def _context(self) -> Any:
        with self._lock:
            if self._ctx is None:
                ctx = multiprocessing.get_context("forkserver")
                ctx.set_forkserver_preload(PRELOAD)
                self._ctx = ctx
            return self._ctx

    def _take(self) -> _Worker:
        with self._lock:
            while self._idle:
                w = self._idle.pop()
                if w.process.is_alive():
                    return w
                w.conn.close()
        return _Worker(self._context())

    def _give_back(self, w: _Worker) -> None:
        with self._lock:
            if len(self._idle) < MAX_IDLE:
                self._idle.append(w)
                return
        w.kill()

    def warm(self, n: int) -> None:
        """Start ``n`` idle solver processes now (the first starts the forkserver: about a second)."""
        started = [_Worker(self._context()) for _ in range(n)]
        for w in started:
            self._give_back(w)

    def warm_in_background(self) -> None:
        """Start the forkserver and one idle solver process in a daemon thread, unless one is idle: the
        first long request then does not wait for the imports (seconds on a loaded machine)."""
        with self._lock:
            if self._idle:
                return

        def start() -> None:
            try:
                self.warm(1)
            except Exception:  # noqa: BLE001 - the first long request will start one and report
                log.exception("could not start a solver process in advance")

        threading.Thread(target=start, name="eye-alloc-solver-warm", daemon=True).start()

    def run(self, fn: Callable[..., Any], args: tuple[Any, ...], timeout_s: float,
            memory_limit_bytes: int | None = None) -> Any:
        """``fn(*args)`` in a solver process; :class:`SolveKilled` after ``timeout_s`` seconds of solving
        (the process is killed before this returns); :class:`SolveOutOfMemory` when it needed more than
        ``memory_limit_bytes`` above the process's start-up size; the solve's own exception is re-raised."""
        w = self._take()
        try:
            w.conn.send((fn, args, memory_limit_bytes))
            t0 = time.monotonic()
            if not w.conn.poll(timeout_s):
                w.kill()
                with self._lock:
                    self.killed += 1
                log.warning("solver process %s killed after %.3g s", w.process.pid, time.monotonic() - t0)
                raise SolveKilled(timeout_s)
            raw = w.conn.recv_bytes()
            # Two pickles back to back: the process's growth, then the answer.
            import io

            buf = io.BytesIO(raw)
            grown = pickle.load(buf)
            out = pickle.load(buf)
            del raw, buf
        except (EOFError, OSError, BrokenPipeError) as exc:
            w.kill()
            code = w.process.exitcode
            if memory_limit_bytes is not None and code is not None and -code in ALLOCATION_FAILURE_SIGNALS:
                # Under the cap, such a death is a native allocation failing: a clean "out of memory".
                log.warning("solver process %s ended by %s under its %.0f MiB address-space cap", w.process.pid,
                            signal.Signals(-code).name, memory_limit_bytes / 2**20)
                with self._lock:
                    self.recycled += 1
                raise SolveOutOfMemory(memory_limit_bytes, signal.Signals(-code).name) from None
            raise WorkerCrashed(f"solver process {w.process.pid} died (exit code {w.process.exitcode})") from exc
        except BaseException:
            if w.process.is_alive() and not w.conn.closed:
                w.kill()
            raise
        if out[0] == "memory" or grown > RECYCLE_BYTES:
            # Its heap is fragmented or large (freed memory is not always returned): a fresh one.
            log.info("solver process %s replaced (resident set grew %.0f MiB)", w.process.pid, grown / 2**20)
            w.kill()
            with self._lock:
                self.recycled += 1
        else:
            self._give_back(w)
        if out[0] == "ok":
            return out[1]
        if out[0] == "memory":
            raise SolveOutOfMemory(memory_limit_bytes)
        if out[0] == "raise":
            raise _rebuild(*out[1:])
        raise WorkerCrashed(out[1])

    def shutdown(self) -> None:
        with self._lock:
            idle, self._idle = self._idle, []
        for w in idle:
            w.kill()


#: The solver processes of this OS process.
POOL = SolverPool()
