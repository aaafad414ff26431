"""``make load``: a bounded load test of the real server on 127.0.0.1.

Starts ``uvicorn service.app:create_app --factory`` (one worker, a bearer token, BODY_LIMIT_BYTES
of 1 MiB) on a free 127.0.0.1 port and sends it a fixed number of requests (default 20 000) from
a fixed number of concurrent clients (default 32; httpx's async client, one connection each), a
seeded mix of:

* ``single``  POST /v1/allocate: a random torque (±3 N·mm per component) at a random Fick gaze
  (±30°) with a random strategy;
* ``batch``   POST /v1/allocate/batch: 100 random torques with per-row ``gazes_deg``;
* ``compare`` POST /v1/compare: two torques through the three strategies;
* ``hold``    POST /v1/hold: a random gaze;
* ``invalid`` one of a set of bad requests (NaN, unknown field, ragged batch, wrong content type,
  no token, invalid JSON, a 1.1 MB body), each with the 4xx it must get.

Every answer is checked: the expected status, a JSON body, and for 200s the fields a client reads
(a known ``status``, finite non-negative forces for the bounded strategies). Anything else, or a
transport error, is an *unexpected* error. Reports throughput, latency percentiles per kind, status
counts, the CPU time the server and the client used, and the server's resident memory (RSS, from
/proc via psutil) after start-up, after a warm-up and after each half of the run (with the peak
sampled every 0.2 s; a leak shows as growth from the first half to the second). Exit status 1 on
any unexpected error.

    .venv/bin/python -m tools.load [--requests 20000] [--concurrency 32] [--seed 7]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import random
import sys
import tempfile
import time
from collections import Counter, defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import psutil

from allocator import STATUSES
from tests.service.conftest import start_live_server

BODY_LIMIT = 1024 * 1024
MIX = (("single", 0.60), ("batch", 0.10), ("compare", 0.05), ("hold", 0.05), ("invalid", 0.20))
STRATEGIES = ("nonnegative_qp", "nonnegative_qp", "min_activation", "pseudo_inverse")
BATCH_ROWS = 100


@dataclass
class Req:
    kind: str
    method: str
    path: str
    expect: int
    json: Any = None
    content: bytes | None = None
    headers: dict[str, str] | None = None
    auth: bool = True


def _gaze(rng: random.Random) -> dict[str, float]:
    return {"horizontal_deg": round(rng.uniform(-30, 30), 3), "vertical_deg": round(rng.uniform(-30, 30), 3)}


def _torque(rng: random.Random) -> list[float]:
    return [round(rng.uniform(-3, 3), 4) for _ in range(3)]


def _invalid(rng: random.Random) -> Req:
    js = {"content-type": "application/json"}
    choices = [
        Req("invalid", "POST", "/v1/allocate", 422, content=b'{"torque": [NaN, 0, 0]}', headers=js),
        Req("invalid", "POST", "/v1/allocate", 422, json={"torque": [1, 0, 0], "speed": 3}),
        Req("invalid", "POST", "/v1/allocate/batch", 422, json={"torques": [[1, 0, 0], [1, 0]]}),
        Req("invalid", "POST", "/v1/allocate", 415, content=b'{"torque": [1, 0, 0]}',
            headers={"content-type": "text/plain"}),
        Req("invalid", "POST", "/v1/allocate", 401, json={"torque": [1, 0, 0]}, auth=False),
        Req("invalid", "POST", "/v1/compare", 422, content=b'{"torques": [[1, 0, 0]', headers=js),
        Req("invalid", "POST", "/v1/hold", 422, json={"gaze": {"horizontal_deg": 70, "vertical_deg": 0}}),
        Req("invalid", "GET", "/v1/model", 422, json=None),  # with ?horizontal_deg=NaN, see _send
    ]
    if rng.random() < 0.02:  # rarely: a body over BODY_LIMIT_BYTES (the server closes that connection)
        return Req("invalid", "POST", "/v1/allocate/batch", 413, content=b" " * (BODY_LIMIT + 100_000), headers=js)
    return rng.choice(choices)


def make_requests(n: int, seed: int) -> list[Req]:
    rng = random.Random(seed)
    kinds, weights = zip(*MIX)
    out = []
    for _ in range(n):
        kind = rng.choices(kinds, weights)[0]
        if kind == "single":
            out.append(Req(kind, "POST", "/v1/allocate", 200,
                           json={"torque": _torque(rng), "gaze": _gaze(rng), "strategy": rng.choice(STRATEGIES)}))
        elif kind == "batch":
            out.append(Req(kind, "POST", "/v1/allocate/batch", 200, json={
                "torques": [_torque(rng) for _ in range(BATCH_ROWS)],
                "gazes_deg": [[round(rng.uniform(-30, 30), 2), round(rng.uniform(-30, 30), 2)] for _ in range(BATCH_ROWS)],
            }))
        elif kind == "compare":
            out.append(Req(kind, "POST", "/v1/compare", 200, json={"torques": [_torque(rng), _torque(rng)],
                                                                    "gaze": _gaze(rng)}))
        elif kind == "hold":
            out.append(Req(kind, "POST", "/v1/hold", 200, json={"gaze": _gaze(rng)}))
        else:
            out.append(_invalid(rng))
    return out


def _forces_ok(rows: Any) -> bool:
    a = np.asarray(rows, dtype=float)
    return bool(np.all(np.isfinite(a)) and np.all(a >= -1e-9))


def verify(req: Req, r: httpx.Response) -> str | None:
    """None when the answer is what the request must get; otherwise what is wrong."""
    if r.status_code != req.expect:
        return f"status {r.status_code} (expected {req.expect}): {r.text[:200]}"
    try:
        body = r.json()
    except json.JSONDecodeError:
        return f"not JSON: {r.text[:200]}"
    if req.expect != 200:
        return None if isinstance(body.get("error"), str) and body.get("message") else f"no error body: {body}"
    if req.kind == "single":
        if body["status"] not in STATUSES:
            return f"unknown status {body['status']}"
        if req.json["strategy"] != "pseudo_inverse" and not _forces_ok(list(body["forces"].values())):
            return f"bad forces {body['forces']}"
    elif req.kind == "batch":
        if body["n"] != BATCH_ROWS or not _forces_ok(body["forces"]) or len(body["status"]) != BATCH_ROWS:
            return "bad batch body"
    elif req.kind == "compare":
        if [e["strategy"] for e in body["results"]] != ["pseudo_inverse", "nonnegative_qp", "min_activation"]:
            return "bad compare body"
    elif req.kind == "hold" and body["status"] not in STATUSES:
        return f"unknown hold status {body['status']}"
    return None


async def _send(client: httpx.AsyncClient, req: Req, token_headers: dict[str, str]) -> httpx.Response:
    headers = {**(token_headers if req.auth else {}), **(req.headers or {})}
    if req.method == "GET":
        return await client.get(req.path, params={"horizontal_deg": "NaN"}, headers=headers)
    if req.content is not None:
        return await client.post(req.path, content=req.content, headers=headers)
    return await client.post(req.path, json=req.json, headers=headers)


async def run_load(url: str, token_headers: dict[str, str], reqs: list[Req], concurrency: int, pid: int) -> dict:
    queue: asyncio.Queue[Req] = asyncio.Queue()
    for r in reqs:
        queue.put_nowait(r)
    latencies: dict[str, list[float]] = defaultdict(list)
    statuses: dict[str, Counter] = defaultdict(Counter)
    unexpected: list[str] = []
    proc = psutil.Process(pid)
    peak = [proc.memory_info().rss]
    done = asyncio.Event()

    async def sample_rss() -> None:
        while not done.is_set():
            peak[0] = max(peak[0], proc.memory_info().rss)
            await asyncio.sleep(0.2)

    async def worker() -> None:
        # One connection per worker: 32 workers are 32 concurrent clients.
        async with httpx.AsyncClient(base_url=url, timeout=60.0, limits=httpx.Limits(max_connections=1)) as client:
            while True:
                try:
                    req = queue.get_nowait()
                except asyncio.QueueEmpty:
                    return
                t0 = time.perf_counter()
                try:
                    r = await _send(client, req, token_headers)
                    problem = verify(req, r)
                    statuses[req.kind][r.status_code] += 1
                except httpx.HTTPError as exc:
                    problem = f"transport error {type(exc).__name__}: {exc}"
                    statuses[req.kind]["error"] += 1
                latencies[req.kind].append(time.perf_counter() - t0)
                if problem is not None:
                    unexpected.append(f"{req.kind} {req.method} {req.path}: {problem}")

    sampler = asyncio.create_task(sample_rss())
    t0 = time.perf_counter()
    await asyncio.gather(*(worker() for _ in range(concurrency)))
    elapsed = time.perf_counter() - t0
    done.set()
    await sampler
    return {"elapsed": elapsed, "latencies": latencies, "statuses": statuses, "unexpected": unexpected,
            "peak_rss": peak[0]}


def merge(a: dict, b: dict) -> dict:
    out = {"elapsed": a["elapsed"] + b["elapsed"], "unexpected": a["unexpected"] + b["unexpected"],
           "peak_rss": max(a["peak_rss"], b["peak_rss"]), "latencies": defaultdict(list),
           "statuses": defaultdict(Counter)}
    for r in (a, b):
        for k, v in r["latencies"].items():
            out["latencies"][k] += v
        for k, v in r["statuses"].items():
            out["statuses"][k].update(v)
    return out


def _pct(xs: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(xs), q)) * 1e3 if xs else math.nan


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--requests", type=int, default=20_000)
    p.add_argument("--concurrency", type=int, default=32)
    p.add_argument("--seed", type=int, default=7)
    args = p.parse_args(argv)
    if not (1 <= args.requests <= 200_000 and 1 <= args.concurrency <= 256):
        p.error("--requests must be 1…200000 and --concurrency 1…256 (the test is bounded)")
    reqs = make_requests(args.requests, args.seed)
    warm = make_requests(200, args.seed + 1)
    with tempfile.TemporaryDirectory() as tmp:
        server = start_live_server(Path(tmp), BODY_LIMIT_BYTES=str(BODY_LIMIT))
        try:
            proc = psutil.Process(server.process.pid)
            rss_start = proc.memory_info().rss
            asyncio.run(run_load(server.url, server.headers, warm, 4, server.process.pid))
            rss_warm = proc.memory_info().rss
            cpu0, client0 = sum(proc.cpu_times()[:2]), time.process_time()
            half = len(reqs) // 2
            res = asyncio.run(run_load(server.url, server.headers, reqs[:half], args.concurrency, server.process.pid))
            rss_half = proc.memory_info().rss
            res2 = asyncio.run(run_load(server.url, server.headers, reqs[half:], args.concurrency, server.process.pid))
            rss_after = proc.memory_info().rss
            server_cpu, client_cpu = sum(proc.cpu_times()[:2]) - cpu0, time.process_time() - client0
            res = merge(res, res2)
            health = httpx.get(f"{server.url}/healthz", timeout=10).json()
            check = httpx.post(f"{server.url}/v1/allocate", json={"torque": [1.0, 0.0, 0.0]}, headers=server.headers,
                               timeout=10).json()
        finally:
            code = server.stop()
        log = server.log()

    mib = 1024 * 1024
    n = sum(len(v) for v in res["latencies"].values())
    every = [x for v in res["latencies"].values() for x in v]
    print(f"load: {n} requests, {args.concurrency} concurrent clients, 1 uvicorn worker on 127.0.0.1, "
          f"{psutil.cpu_count()} CPUs shared by client and server")
    print(f"elapsed {res['elapsed']:.1f} s, throughput {n / res['elapsed']:.0f} requests/s; CPU time: server "
          f"{server_cpu:.0f} s ({server_cpu / n * 1e3:.1f} ms per request), client {client_cpu:.0f} s")
    print(f"{'kind':8} {'count':>6} {'p50 ms':>8} {'p90 ms':>8} {'p99 ms':>8} {'max ms':>8}  statuses")
    for kind, _ in MIX:
        xs = res["latencies"].get(kind, [])
        st = ", ".join(f"{k}×{v}" for k, v in sorted(res["statuses"][kind].items(), key=str))
        print(f"{kind:8} {len(xs):6d} {_pct(xs, 50):8.1f} {_pct(xs, 90):8.1f} {_pct(xs, 99):8.1f} "
              f"{_pct(xs, 100):8.1f}  {st}")
    print(f"{'all':8} {n:6d} {_pct(every, 50):8.1f} {_pct(every, 90):8.1f} {_pct(every, 99):8.1f} {_pct(every, 100):8.1f}")
    print(f"server RSS: {rss_start / mib:.0f} MiB after start, {rss_warm / mib:.0f} MiB after warm-up "
          f"(200 requests), {rss_half / mib:.0f} MiB after the first half, {rss_after / mib:.0f} MiB after the "
          f"second (peak {res['peak_rss'] / mib:.0f} MiB)")
    print(f"after the run: /healthz {health}, valid request status {check.get('status')}; "
          f"server exit {code}, {'no traceback' if 'Traceback' not in log else 'TRACEBACK in the server log'}")
    bad = res["unexpected"]
    print(f"unexpected errors: {len(bad)}")
    for line in bad[:20]:
        print("  ", line)
    ok = not bad and health == {"status": "ok"} and check.get("status") == "optimal" and code == 0 \
        and "Traceback" not in log
    print("load: OK" if ok else "load: FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
