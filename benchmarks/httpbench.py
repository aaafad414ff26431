"""HTTP path: ``POST /v1/allocate`` under a real load generator (wrk) against a bare FastAPI echo app
on the same uvicorn settings, 1 and 2 workers; single-request latency against an echo endpoint on the
same app; and one ``POST /v1/allocate/batch`` of 1e5 rows end to end. Loopback only, bounded
durations (``WRK_DURATION_S``, default 5 s per run) and counts.

wrk (Debian package ``wrk``) is run when it is installed; without it that part is reported as
skipped. Each wrk run sends a rotating set of seeded bodies, each with its own torque and gaze (a gaze
per sample, as an eye tracker sends them), and the echo app gets the same bodies. Runs alternate
echo / allocate so both see the same machine load. ``python -m benchmarks.httpbench`` prints the wrk
table alone.

The server is the production app (``service.app.create_app``, default settings except a batch limit
large enough for the batch) with one extra route mounted by this module only: ``POST /bench/echo``
returns the request body unchanged, so it pays for the same uvicorn, middleware and keep-alive
connection but no validation or solving. uvicorn runs in a subprocess (one worker, loopback); the
client is one ``httpx.Client`` with a kept-alive connection, requests sent one after another.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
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


def echo_app():
    """App factory for uvicorn: a bare FastAPI app whose only route echoes the JSON body (the anchor)."""
    from fastapi import FastAPI, Request, Response

    app = FastAPI()

    async def echo(request: Request) -> Response:
        return Response(await request.body(), media_type="application/json")

    echo.__annotations__ = {"request": Request, "return": Response}
    app.add_api_route("/v1/allocate", echo, methods=["POST"])

    async def healthz() -> dict:
        return {"status": "ok"}

    healthz.__annotations__ = {"return": dict}
    app.add_api_route("/healthz", healthz, methods=["GET"])
    return app


def stub_app():
    """App factory for uvicorn, benchmark double: the production app with ``allocator.allocate``
    returning one precomputed result. It measures the service's own path (validation, routing,
    serialisation, HTTP) apart from the library call, which is the library's benchmark."""
    import allocator

    from service.app import create_app

    result = allocator.allocate([1.0, 0.2, -0.5], gaze={"horizontal_deg": 10.0, "vertical_deg": 5.0})
    allocator.allocate = lambda *a, **k: result
    return create_app()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """uvicorn serving :func:`bench_app` on 127.0.0.1 in a subprocess."""

    def __init__(self, batch_limit: int = 100_000, factory: str = "benchmarks.httpbench:bench_app", workers: int = 1):
        self.port = _free_port()
        env = dict(os.environ, BENCH_BATCH_LIMIT=str(batch_limit), API_TOKEN="")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "uvicorn", factory, "--factory", "--host", "127.0.0.1",
             "--port", str(self.port), "--log-level", "warning", "--no-access-log", "--workers", str(workers)],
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
    rng = np.random.default_rng(12)
    n = min(500, len(torques))
    gz = rng.uniform(-30.0, 30.0, size=(n, 2))
    wrk = run_wrk(torques[:n], gz)
    stream = run_stream(torques[:n], gz)
    return {
        "wrk": wrk,
        "stream": stream,
        "single": {"echo": e, "allocate": a, "ratio_median": a["median_ms"] / e["median_ms"]},
        "batch": {
            "rows": batch_rows,
            "request_bytes": len(batch_body),
            "response_bytes": len(body),
            "round_trip_s_best": min(batch_times),
            "round_trip_s_all": batch_times,
            "client_json_decode_s_best": min(decode_times),
            "server_solve_time_ms": None if data.get("solve_time_s") is None else data["solve_time_s"] * 1e3,
            "n_reference": data.get("n_reference"),
        },
    }


# ----------------------------------------------------------------------------------------- wrk

_LUA = """
local bodies = {}
for line in io.lines("%s") do bodies[#bodies + 1] = line end
local i = 0
wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
request = function()
  i = i %% #bodies + 1
  return wrk.format(nil, "/v1/allocate", nil, bodies[i])
end
"""


def _ms(text: str) -> float:
    m = re.fullmatch(r"([\d.]+)(us|ms|s)", text)
    if not m:
        raise ValueError(f"wrk latency {text!r}")
    return float(m.group(1)) * {"us": 1e-3, "ms": 1.0, "s": 1e3}[m.group(2)]


def _wrk(url: str, script: str, connections: int, duration_s: float) -> dict:
    threads = min(2, connections)
    out = subprocess.run(
        ["wrk", "-t", str(threads), "-c", str(connections), "-d", f"{duration_s:g}s", "--latency", "-s", script, url],
        capture_output=True, text=True, timeout=duration_s + 60, check=True,
    ).stdout
    rps = float(re.search(r"Requests/sec:\s+([\d.]+)", out).group(1))
    lat = dict(re.findall(r"^\s+(50|90|99)%\s+(\S+)\s*$", out, re.M))
    if len(lat) != 3:
        raise RuntimeError(f"wrk printed no latency distribution for {url}:\n{out[-1200:]}")
    bad = re.search(r"Non-2xx or 3xx responses:\s+(\d+)", out)
    errors = re.search(r"Socket errors: (.*)$", out, re.M)
    return {"requests_per_s": rps, "p50_ms": _ms(lat["50"]), "p90_ms": _ms(lat["90"]), "p99_ms": _ms(lat["99"]),
            "non_2xx": int(bad.group(1)) if bad else 0, "socket_errors": errors.group(1) if errors else None}


def _library_ms(torques: np.ndarray, gazes: np.ndarray) -> float:
    """Median time of the library call a request makes (``allocator.allocate``, a new gaze each), ms,
    measured in this process between the wrk runs: the part of the latency that is not HTTP."""
    import allocator

    model = allocator.EyeModel.named("miller_demer")
    times = []
    for t, g in zip(torques, gazes):
        t0 = time.perf_counter()
        allocator.allocate(t.tolist(), model=model, gaze={"horizontal_deg": float(g[0]), "vertical_deg": float(g[1])})
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e3


def run_wrk(torques: np.ndarray, gazes: np.ndarray, *, workers: tuple[int, ...] = (1, 2),
            duration_s: float | None = None) -> dict:
    """wrk against the echo app and the service, each with ``workers`` uvicorn workers: 16 connections
    (throughput) and 1 connection (latency). ``torques`` (n, 3) N·mm, ``gazes`` (n, 2) degrees."""
    if shutil.which("wrk") is None:
        return {"skipped": "wrk is not installed (apt-get install wrk)"}
    duration_s = float(os.environ.get("WRK_DURATION_S", "5")) if duration_s is None else duration_s
    lines = [json.dumps({"torque": [float(x) for x in t],
                         "gaze": {"horizontal_deg": float(g[0]), "vertical_deg": float(g[1])}})
             for t, g in zip(torques, gazes)]
    out: dict = {"duration_s": duration_s, "bodies": len(lines), "runs": {}}
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "bodies.jsonl")
        with open(data, "w") as f:
            f.write("\n".join(lines) + "\n")
        script = os.path.join(tmp, "post.lua")
        with open(script, "w") as f:
            f.write(_LUA % data)
        for w in workers:
            with Server(factory="benchmarks.httpbench:echo_app", workers=w) as echo, \
                    Server(factory="service.app:create_app", workers=w) as svc, \
                    Server(factory="benchmarks.httpbench:stub_app", workers=w) as stub:
                # Warm-up: imports, the first solves, every worker's first connection.
                _wrk(svc.url, script, 4, 2.0)
                _wrk(stub.url, script, 4, 1.0)
                _wrk(echo.url, script, 4, 1.0)
                row: dict = {}
                for c in (16, 1):
                    row[f"echo_c{c}"] = _wrk(echo.url, script, c, duration_s)
                    row[f"allocate_c{c}"] = _wrk(svc.url, script, c, duration_s)
                    row[f"stub_c{c}"] = _wrk(stub.url, script, c, duration_s)
                row["library_ms_per_call"] = _library_ms(torques, gazes)
                row["throughput_ratio_c16"] = row["allocate_c16"]["requests_per_s"] / row["echo_c16"]["requests_per_s"]
                row["p50_ratio_c1"] = row["allocate_c1"]["p50_ms"] / row["echo_c1"]["p50_ms"]
                out["runs"][str(w)] = row
    return out


def wrk_markdown(res: dict) -> str:
    if "skipped" in res:
        return f"wrk: skipped ({res['skipped']})\n"
    L = [f"wrk, {res['duration_s']:g} s per run, {res['bodies']} rotating bodies (a torque and a gaze each), "
         "loopback; echo = bare FastAPI app echoing the body, same uvicorn settings; stub = the service with "
         "the library call replaced by a precomputed result (the service's own path).", "",
         "| workers | app | c16 req/s | c16 p50 ms | c1 req/s | c1 p50 ms | c1 p99 ms | non-2xx |",
         "|---:|---|---:|---:|---:|---:|---:|---:|"]
    for w, row in res["runs"].items():
        for app in ("echo", "allocate", "stub"):
            a, b = row[f"{app}_c16"], row[f"{app}_c1"]
            L.append(f"| {w} | {app} | {a['requests_per_s']:.0f} | {a['p50_ms']:.2f} | {b['requests_per_s']:.0f} | "
                     f"{b['p50_ms']:.2f} | {b['p99_ms']:.2f} | {a['non_2xx'] + b['non_2xx']} |")
        L.append(f"| {w} | **ratio** | **{row['throughput_ratio_c16']:.2f}×** | | | **{row['p50_ratio_c1']:.2f}×** | | |")
        L.append(f"| {w} | library call alone | | | | {row['library_ms_per_call']:.2f} | | |")
        L.append(f"| {w} | stub / echo | {row['stub_c16']['requests_per_s'] / row['echo_c16']['requests_per_s']:.2f}× | | | "
                 f"{row['stub_c1']['p50_ms'] / row['echo_c1']['p50_ms']:.2f}× | | |")
    return "\n".join(L) + "\n"


# -------------------------------------------------------------------------------------- stream

def _stream_rate(url: str, messages: list[str], samples_per_message: int, window: int) -> dict:
    """Send ``messages`` over one WebSocket keeping ``window`` unanswered; samples/s over the whole run."""
    import orjson  # what a lab client decoding 1000-row answers at this rate would use
    from websockets.sync.client import connect

    # compression=None: permessage-deflate of 100-kB messages cost more than the solves (measured).
    with connect(url, open_timeout=30, max_size=None, compression=None) as ws:
        t0 = time.perf_counter()
        sent = received = 0
        errors = 0
        while received < len(messages):
            while sent < len(messages) and sent - received < window:
                ws.send(messages[sent])
                sent += 1
            answer = orjson.loads(ws.recv(timeout=60))
            errors += answer.get("type") == "error"
            received += 1
        elapsed = time.perf_counter() - t0
    return {"messages": len(messages), "samples": len(messages) * samples_per_message, "elapsed_s": elapsed,
            "samples_per_s": len(messages) * samples_per_message / elapsed, "errors": errors}


def run_stream(torques: np.ndarray, gazes: np.ndarray, *, blocks: tuple[int, ...] = (200, 1000),
               samples: int = 60_000, singles: int = 1000, window: int = 4) -> dict:
    """/v1/stream on one uvicorn worker: ``samples`` samples (a gaze each) in blocks of each size in
    ``blocks``, and ``singles`` one-sample messages; one connection, ``window`` messages in flight."""
    n = len(torques)

    def block_msgs(block: int) -> list[str]:
        idx = [np.arange(k * block, (k + 1) * block) % n for k in range(max(1, samples // block))]
        return [json.dumps({"torques": torques[i].tolist(), "gazes_deg": gazes[i].tolist()}) for i in idx]

    single_msgs = [json.dumps({"torque": torques[k % n].tolist(), "gaze": gazes[k % n].tolist()})
                   for k in range(singles)]
    out: dict = {"window": window}
    with Server(factory="service.app:create_app") as svc:
        url = svc.url.replace("http://", "ws://") + "/v1/stream"
        for block in blocks:
            msgs = block_msgs(block)
            _stream_rate(url, msgs[:5], block, window)  # warm-up
            out[f"block_{block}"] = {"block": block, **_stream_rate(url, msgs, block, window)}
        out["singles"] = _stream_rate(url, single_msgs, 1, window)
    return out


def stream_markdown(res: dict) -> str:
    L = ["| message | samples | s | samples/s | errors |", "|---|---:|---:|---:|---:|"]
    for k, v in res.items():
        if not isinstance(v, dict):
            continue
        name = f"block of {v['block']}" if "block" in v else "one sample"
        L.append(f"| {name} | {v['samples']} | {v['elapsed_s']:.2f} | {v['samples_per_s']:.0f} | {v['errors']} |")
    return "\n".join(L) + "\n"


if __name__ == "__main__":
    rng = np.random.default_rng(12)
    T = rng.uniform(-3.0, 3.0, size=(500, 3))
    G = rng.uniform(-30.0, 30.0, size=(500, 2))
    result = run_wrk(T, G)
    stream = run_stream(T, G)
    print(json.dumps({"wrk": result, "stream": stream}, indent=1))
    print(wrk_markdown(result))
    print(stream_markdown(stream))


def section(ctx: dict) -> dict:
    """For ``python -m benchmarks``: wrk against a bare echo app and the service (1 and 2 workers), and
    the /v1/stream rate; skipped with --no-http."""
    if ctx["no_http"]:
        return {"skipped": "--no-http"}
    w = ctx["workloads"]["gazes"]
    n = 2000
    return {"wrk": run_wrk(w.torques[:n], w.gazes[:n], duration_s=2.0 if ctx["quick"] else None),
            "stream": run_stream(w.torques, w.gazes, samples=10_000 if ctx["quick"] else 60_000)}


def section_markdown(res: dict) -> list[str]:
    if "skipped" in res:
        return [f"skipped: {res['skipped']}"]
    return wrk_markdown(res["wrk"]).splitlines() + [""] + stream_markdown(res["stream"]).splitlines()
