"""HTTP path: single ``POST /v1/allocate`` latency against an echo endpoint on the same app, and one
``POST /v1/allocate/batch`` of 1e5 rows end to end. Loopback only, bounded counts.

The server is the production app (``service.app.create_app``, default settings except a batch limit
large enough for the batch) with one extra route mounted by this module only: ``POST /bench/echo``
returns the request body unchanged, so it pays for the same uvicorn, middleware and keep-alive
connection but no validation or solving. uvicorn runs in a subprocess (one worker, loopback); the
client is one ``httpx.Client`` with a kept-alive connection, requests sent one after another.
"""

from __future__ import annotations

import json
import os
import socket
import statistics
import subprocess
import sys
import time

import numpy as np

ECHO_PATH = "/bench/echo"


def bench_app():
    """App factory for uvicorn: the production app plus the echo route (benchmark only)."""
    from fastapi import Request, Response

    from service.app import create_app
    from service.settings import Settings

    app = create_app(Settings(batch_limit=int(os.environ.get("BENCH_BATCH_LIMIT", "100000")),
                              body_limit_bytes=64 * 1024 * 1024))

    async def echo(request: Request) -> Response:
        return Response(await request.body(), media_type="application/json")

    # Annotations resolved here, not as strings (this module uses postponed annotations).
    echo.__annotations__ = {"request": Request, "return": Response}
    app.add_api_route(ECHO_PATH, echo, methods=["POST"], include_in_schema=False)
    return app


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """uvicorn serving :func:`bench_app` on 127.0.0.1 in a subprocess."""

    def __init__(self, batch_limit: int):
        self.port = _free_port()
        env = dict(os.environ, BENCH_BATCH_LIMIT=str(batch_limit), API_TOKEN="")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "uvicorn", "benchmarks.httpbench:bench_app", "--factory", "--host", "127.0.0.1",
             "--port", str(self.port), "--log-level", "warning", "--no-access-log"],
            env=env, cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
        )
        self.url = f"http://127.0.0.1:{self.port}"

    def __enter__(self) -> Server:
        import httpx

        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"server exited: {self.proc.stderr.read().decode()[-2000:]}")
            try:
                if httpx.get(self.url + "/healthz", timeout=1.0).status_code == 200:
                    return self
            except httpx.HTTPError:
                pass
            time.sleep(0.2)
        raise RuntimeError("server did not start within 60 s")

    def __exit__(self, *exc) -> None:
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()


def _latencies(client, path: str, bodies: list[bytes]) -> list[float]:
    out = []
    headers = {"content-type": "application/json"}
    for b in bodies:
        t0 = time.perf_counter()
        r = client.post(path, content=b, headers=headers)
        r.read()
        out.append(time.perf_counter() - t0)
        if r.status_code != 200:
            raise RuntimeError(f"{path}: HTTP {r.status_code}: {r.text[:300]}")
    return out


def run(torques: np.ndarray, *, n_single: int = 400, batch_rows: int = 100_000, batch_reps: int = 3) -> dict:
    """``torques`` (≥ max(n_single, batch_rows), 3) N·mm: the benchmark's seeded requests."""
    import httpx

    singles = [json.dumps({"torque": [float(x) for x in t]}).encode() for t in torques[:n_single]]
    batch_body = json.dumps({"torques": torques[:batch_rows].tolist()}).encode()
    with Server(batch_rows) as srv, httpx.Client(base_url=srv.url, timeout=120.0) as client:
        _latencies(client, ECHO_PATH, singles[:50])  # warm up both routes and the connection
        _latencies(client, "/v1/allocate", singles[:50])
        echo, alloc = [], []
        # Interleaved in blocks so both endpoints see the same machine load.
        for k in range(0, n_single, 50):
            echo += _latencies(client, ECHO_PATH, singles[k:k + 50])
            alloc += _latencies(client, "/v1/allocate", singles[k:k + 50])
        batch_times, decode_times = [], []
        r = client.post("/v1/allocate/batch", content=batch_body, headers={"content-type": "application/json"})
        r.raise_for_status()  # warm-up (imports, first large allocation)
        for _ in range(batch_reps):
            t0 = time.perf_counter()
            r = client.post("/v1/allocate/batch", content=batch_body, headers={"content-type": "application/json"})
            body = r.read()
            t1 = time.perf_counter()
            r.raise_for_status()
            data = json.loads(body)
            t2 = time.perf_counter()
            batch_times.append(t1 - t0)
            decode_times.append(t2 - t1)
        assert data["n"] == batch_rows

    def stats(xs: list[float]) -> dict:
        xs = sorted(xs)
        return {"median_ms": statistics.median(xs) * 1e3, "p90_ms": xs[int(0.9 * (len(xs) - 1))] * 1e3,
                "min_ms": xs[0] * 1e3, "count": len(xs)}

    e, a = stats(echo), stats(alloc)
    return {
        "single": {"echo": e, "allocate": a, "ratio_median": a["median_ms"] / e["median_ms"]},
        "batch": {
            "rows": batch_rows,
            "request_bytes": len(batch_body),
            "response_bytes": len(body),
            "round_trip_s_best": min(batch_times),
            "round_trip_s_all": batch_times,
            "client_json_decode_s_best": min(decode_times),
            "server_solve_time_ms": data.get("solve_time_ms"),
            "n_reference": data.get("n_reference"),
        },
    }
