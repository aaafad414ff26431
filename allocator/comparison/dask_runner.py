"""Run comparison partitions on a Dask distributed cluster (``local[:WORKERS]`` or ``tcp://HOST:PORT``).

Each task is one :func:`allocator.allocate_batch` call (one strategy × one contiguous partition of the
requests) executed by :func:`allocator.comparison.runner.run_partition`, the same function the in-process
run uses, so both produce the same numbers. The model travels as its JSON dictionary and the worker
checks that it rebuilt the same content hash with the same package version.
"""

from __future__ import annotations

import logging
import os
import re
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from .._errors import OptionError

__all__ = ["parse_dask_spec", "dask_client", "run_tasks", "DASK_FORMS"]

DASK_FORMS = ("local", "local:WORKERS", "tcp://HOST:PORT")
_LOCAL = re.compile(r"^local(?::(\d+))?$")
_ADDRESS = re.compile(r"^(tcp|tls)://[^\s:/]+:\d{1,5}$")


def parse_dask_spec(spec: str) -> tuple[str, Any]:
    """``"local"`` → ("local", workers = min(4, CPUs)); ``"local:W"`` → ("local", W);
    ``"tcp://HOST:PORT"`` → ("address", spec)."""
    if not isinstance(spec, str):
        raise OptionError("dask", f"must be a string, got {type(spec).__name__}", choices=DASK_FORMS)
    m = _LOCAL.match(spec.strip())
    if m:
        workers = int(m.group(1)) if m.group(1) else min(4, os.cpu_count() or 1)
        if workers < 1:
            raise OptionError("dask", f"local needs at least one worker, got {workers}", choices=DASK_FORMS)
        return "local", workers
    if _ADDRESS.match(spec.strip()):
        return "address", spec.strip()
    raise OptionError("dask", f"unrecognised cluster {spec!r}", choices=DASK_FORMS)


@contextmanager
def dask_client(dask: Any, *, processes: bool = True) -> Iterator[tuple[Any, dict[str, Any]]]:
    """A connected ``distributed.Client`` and a description (address, workers) for the manifest.

    ``dask``: a spec string (:func:`parse_dask_spec`) or an existing ``Client`` (left open). ``local``
    starts a ``LocalCluster`` with one thread per worker (``processes=False`` keeps workers in-process).
    """
    from distributed import Client, LocalCluster

    if isinstance(dask, Client):
        info = dask.scheduler_info()
        yield dask, {"engine": "dask", "address": info.get("address", ""), "workers": len(info.get("workers", {}))}
        return
    kind, value = parse_dask_spec(dask)
    if kind == "local":
        cluster = LocalCluster(n_workers=value, threads_per_worker=1, processes=processes,
                               dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
        try:
            yield client, {"engine": "dask", "address": f"local:{value}", "workers": value}
        finally:
            client.close()
            cluster.close()
        return
    try:
        client = Client(value, timeout=10)
    except (OSError, TimeoutError) as exc:
        raise OptionError("dask", f"cannot connect to the Dask scheduler at {value} ({exc})", choices=DASK_FORMS) from None
    try:
        workers = len(client.scheduler_info().get("workers", {}))
        if workers == 0:
            try:
                client.wait_for_workers(1, timeout=30)
            except (OSError, TimeoutError):
                raise OptionError("dask", f"the scheduler at {value} has no workers (waited 30 s)") from None
            workers = len(client.scheduler_info().get("workers", {}))
        yield client, {"engine": "dask", "address": value, "workers": workers}
    finally:
        client.close()


def run_tasks(
    client: Any,
    fn: Callable[..., dict[str, Any]],
    tasks: Sequence[tuple[Any, ...]],
    progress: Callable[[int, int, str], None] | None = None,
    names: Sequence[str] | None = None,
) -> list[dict[str, Any]]:
    """Submit ``fn(*args)`` for every task, report progress (``(0, total, "")`` once submitted, then as
    they finish), return results in task order."""
    from distributed import as_completed

    futures = [client.submit(fn, *args, pure=False) for args in tasks]
    if progress is not None:
        progress(0, len(futures), "")
    index = {f.key: k for k, f in enumerate(futures)}
    out: list[dict[str, Any] | None] = [None] * len(futures)
    done = 0
    for fut in as_completed(futures):
        k = index[fut.key]
        out[k] = fut.result()
        done += 1
        if progress is not None:
            progress(done, len(futures), names[k] if names else "")
    return out  # type: ignore[return-value]
