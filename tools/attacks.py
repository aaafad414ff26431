"""Issue 21's attacks, bounded, against a real uvicorn on 127.0.0.1 (``python -m tools.fuzz --attacks``).

Each attack is one of the shapes that once stalled the event loop, ate memory or got a wrong answer
marked optimal, at a bounded size. A fresh server (default settings but a bearer token) takes them
one after the other; for each the report gives: requests sent, statuses, 5xx (goal 0), the worst
``/healthz`` latency while it ran (polled every 50 ms **from another process**, goal < 0.3 s), the
growth of the server's memory (its resident set plus its solver processes', after the attack and a
1 s settle, against the start; goal: back within 100 MB) and its peak, and for the tiny torques the
answers marked ``optimal`` that an independent solve contradicts (goal 0).

The attacks (``ATTACKS``):

* ``inline_models``: inline models of 7, 9, 12 and 16 muscles (the bundled six repeated, points moved
  0.3 mm) × every strategy and recruitment criterion (polynomial p 3 and 10, linear, min_max),
  ``POST /v1/allocate`` with [0, 0, 300] and [1, 0.5, -0.2] N·mm, two clients at once;
* ``tiny_torques``: 120 random directions at |T| 10⁻⁹…10⁻³ N·mm and random gazes (±40°), one batch
  per strategy/criterion (nonnegative_qp; recruitment polynomial, linear, min_max) and every twelfth
  row also as a single request; each answer against the independent solve of
  ``tests/allocator/formulations/test_tiny_torques.py`` (BVLS, HiGHS, Clarabel in units of ‖T‖);
* ``compare_recruitment``: ``/v1/compare`` with eight recruitment entries p 10, 9.99, …, eight at once;
* ``parallel_recruitment``: 32 parallel ``/v1/allocate`` recruitment p 10, left eye;
* ``ws_flood``: one WebSocket pipelining 10 000 sample messages while another client allocates;
* ``big_bodies``: four concurrent 100 000-row batches (3.3 MB each), twice (503 ``server_busy`` for the
  ones beyond MAX_CONCURRENT_SOLVES is the documented answer, counted apart from the 5xx);
* ``sequence_whole``: two concurrent whole-horizon sequences of 2 000 steps and one of 20 000
  (refused by the cost gate), plus two causal ones of 20 000 steps;
* ``recording``: two concurrent 20 000-sample recordings (defaults), one with ``pseudo_inverse``
  (a solve per sample: refused by the cost gate);
* ``temporal_stream``: a temporal stream session sending 20 blocks of 1 000 samples pipelined.
"""

from __future__ import annotations

import json
import tempfile
import threading
import time
import warnings
from collections import Counter
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import psutil

__all__ = ["ATTACKS", "run_attacks", "tree_rss"]

MUSCLE_COUNTS = (7, 9, 12, 16)
STRATEGY_CASES = [("pseudo_inverse", {}), ("nonnegative_qp", {}), ("min_activation", {}), ("recruitment", {}),
                  ("recruitment", {"p": 10}), ("recruitment", {"criterion": "linear"}),
                  ("recruitment", {"criterion": "min_max"})]
TINY_CASES = [("nonnegative_qp", {}, "effort"), ("recruitment", {}, "polynomial"),
              ("recruitment", {"criterion": "linear"}, "linear"), ("recruitment", {"criterion": "min_max"}, "min_max")]


class Stats:
    """What one attack did: statuses, wrong-but-optimal answers, notes."""

    def __init__(self) -> None:
        self.statuses: Counter = Counter()
        self.wrong = 0
        self.checked = 0
        self.notes: list[str] = []
        self.lock = threading.Lock()

    def status(self, code: int | str) -> None:
        with self.lock:
            self.statuses[code] += 1


def tree_rss(pid: int) -> int:
    """Resident set of process ``pid`` and its living children (bytes)."""
    p = psutil.Process(pid)
    total = p.memory_info().rss
    for c in p.children(recursive=True):
        try:
            total += c.memory_info().rss
        except psutil.NoSuchProcess:
            pass
    return total


def _post(server: Any, stats: Stats, path: str, body: Any, timeout: float = 300) -> tuple[int, Any]:
    content = json.dumps(body).encode()
    with httpx.Client(base_url=server.url, headers={**server.headers, "content-type": "application/json"},
                      timeout=timeout) as c:
        try:
            r = c.post(path, content=content)
        except httpx.HTTPError as exc:
            stats.status(f"transport:{type(exc).__name__}")
            return -1, None
    stats.status(r.status_code)
    try:
        return r.status_code, r.json()
    except json.JSONDecodeError:
        stats.notes.append(f"{path}: not JSON ({r.status_code})")
        return r.status_code, None


def _parallel(n: int, fn: Callable[[int], Any]) -> list[Any]:
    with ThreadPoolExecutor(n) as ex:
        return list(ex.map(fn, range(n)))


def inline_models(server: Any, stats: Stats) -> None:
    from benchmarks.costs import model_of

    bodies = [{"torque": T, "strategy": s, "options": o, "model": model_of(n)}
              for n in MUSCLE_COUNTS for s, o in STRATEGY_CASES for T in ([0, 0, 300], [1, 0.5, -0.2])]

    def one(i: int) -> None:
        for b in bodies[i::2]:
            code, out = _post(server, stats, "/v1/allocate", b)
            if code not in (200, 422):
                stats.notes.append(f"{len(b['model']['muscles'])} muscles {b['strategy']} {b['options']}: {code} {out}")
    _parallel(2, one)


def tiny_torques(server: Any, stats: Stats) -> None:
    from allocator import EyeModel
    from allocator.model import default_upper
    from tests.allocator.formulations.test_tiny_torques import _reference, _rows

    model = EyeModel.default()
    gz, T = _rows(120, seed=2121, lo=-9.0, hi=-3.0)
    G = model.moment_matrix(gz)
    c = model.lam / model.max_force
    for strategy, opts, criterion in TINY_CASES:
        code, out = _post(server, stats, "/v1/allocate/batch",
                          {"torques": T.tolist(), "gazes_deg": gz.tolist(), "strategy": strategy, "options": opts})
        if code != 200:
            stats.notes.append(f"tiny {strategy} {opts}: {code}")
            continue
        forces, status = np.asarray(out["forces"]), out["status"]
        singles = {}
        for i in range(0, len(T), 12):
            g = {"horizontal_deg": float(gz[i, 0]), "vertical_deg": float(gz[i, 1])}
            sc, so = _post(server, stats, "/v1/allocate", {"torque": T[i].tolist(), "gaze": g, "strategy": strategy,
                                                            "options": opts})
            if sc == 200:
                singles[i] = (np.array([so["forces"][m] for m in model.muscles]), so["status"])
        if strategy == "recruitment":
            H, u = G / c[None, None, :], np.ones(6)
        else:
            H, u = G, default_upper(model) * np.ones(6)
        for i in range(len(T)):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                x, att = _reference(H[i], T[i], u, criterion)
            want = x / c if strategy == "recruitment" else x  # activations a = c F → forces
            scale = np.abs(want).max() or 1.0
            tol = {"polynomial": 1e-4, "min_max": 1e-3}.get(criterion, 1e-5)
            for got, st in [(forces[i], status[i])] + ([singles[i]] if i in singles else []):
                stats.checked += 1
                if st == "optimal" and (not att or np.abs(got - want).max() > tol * scale):
                    stats.wrong += 1
                    stats.notes.append(f"wrong optimal: {strategy} {opts} |T|={np.linalg.norm(T[i]):.2e} "
                                       f"off by {np.abs(got - want).max() / scale:.2e} (attainable: {att})")
                elif st != ("optimal" if att else "unattainable"):
                    stats.notes.append(f"status {st} where the reference says {'optimal' if att else 'unattainable'}: "
                                       f"{strategy} {opts} |T|={np.linalg.norm(T[i]):.2e}")


def compare_recruitment(server: Any, stats: Stats) -> None:
    entries = [{"strategy": "recruitment", "options": {"p": 10 - k / 100}} for k in range(8)]
    body = {"torques": [[0, 0, 3], [1, 0, 0], [0, 2, 0]], "strategies": entries}
    _parallel(8, lambda i: _post(server, stats, "/v1/compare", body))


def parallel_recruitment(server: Any, stats: Stats) -> None:
    body = {"torque": [0, 0, 3], "strategy": "recruitment", "options": {"p": 10}, "eye": "left"}
    _parallel(32, lambda i: _post(server, stats, "/v1/allocate", body))


def ws_flood(server: Any, stats: Stats, n: int = 10_000) -> None:
    from websockets.sync.client import connect

    url = server.url.replace("http://", "ws://") + "/v1/stream"
    other: list[float] = []

    def allocate_meanwhile() -> None:
        for _ in range(20):
            t0 = time.monotonic()
            _post(server, stats, "/v1/allocate", {"torque": [1, 0, 0]})
            other.append(time.monotonic() - t0)
            time.sleep(0.05)

    with connect(url, additional_headers=server.headers, open_timeout=30, max_queue=None) as ws:
        msg = json.dumps({"torque": [0.5, 0.1, 1.0], "gaze": [10, 5]})
        sender = threading.Thread(target=lambda: [ws.send(msg) for _ in range(n)])
        meanwhile = threading.Thread(target=allocate_meanwhile)
        sender.start()
        meanwhile.start()
        for _ in range(n):
            a = json.loads(ws.recv(timeout=120))
            stats.status("ws:" + a["type"])
        sender.join()
        meanwhile.join()
    stats.notes.append(f"another client's /v1/allocate meanwhile: worst {max(other):.3f} s")


def big_bodies(server: Any, stats: Stats) -> None:
    rows = np.random.default_rng(3).uniform(-2, 2, size=(100_000, 3)).round(6).tolist()
    for _ in range(2):
        _parallel(4, lambda i: _post(server, stats, "/v1/allocate/batch", {"torques": rows}))


def _sequence(n: int, horizon: str) -> dict[str, Any]:
    from tests.allocator.temporal.sequences import saccade

    T, gz, t = saccade(4, N=n)
    return {"torques": T.round(6).tolist(), "gazes_deg": gz.round(4).tolist(), "times_s": t.tolist(),
            "horizon": horizon, "temporal": {"smoothing": 1.0, "rate_limit_N_per_s": 25.0, "activation_ms": "upat"}}


def sequence_whole(server: Any, stats: Stats) -> None:
    whole = _sequence(2000, "whole")
    _parallel(2, lambda i: _post(server, stats, "/v1/allocate/sequence", whole))
    code, out = _post(server, stats, "/v1/allocate/sequence", _sequence(20_000, "whole"))
    if code != 422:
        stats.notes.append(f"a 20 000-step whole sequence was not refused: {code}")
    causal = _sequence(20_000, "causal")
    _parallel(2, lambda i: _post(server, stats, "/v1/allocate/sequence", causal))


def recording(server: Any, stats: Stats) -> None:
    from service import examples

    t = np.arange(20_000) * 1e-3
    body = dict(examples.RECORDING["saccade"]["value"], times_s=t.tolist(),
                rightward_deg=(10 * np.sin(2 * np.pi * 2 * t)).round(4).tolist(),
                upward_deg=(5 * np.cos(2 * np.pi * 1.3 * t)).round(4).tolist())
    _parallel(2, lambda i: _post(server, stats, "/v1/recording", body))
    code, _ = _post(server, stats, "/v1/recording", dict(body, strategy="pseudo_inverse"))
    if code != 422:
        stats.notes.append(f"a 20 000-sample per-sample-solve recording was not refused: {code}")


def temporal_stream(server: Any, stats: Stats, blocks: int = 20) -> None:
    from websockets.sync.client import connect

    seq = _sequence(blocks * 1000, "causal")
    url = server.url.replace("http://", "ws://") + "/v1/stream"
    with connect(url, additional_headers=server.headers, open_timeout=30, max_queue=None) as ws:
        ws.send(json.dumps({"type": "config", "temporal": seq["temporal"]}))
        stats.status("ws:" + json.loads(ws.recv(timeout=60))["type"])
        for k in range(blocks):
            s = slice(1000 * k, 1000 * (k + 1))
            ws.send(json.dumps({"torques": seq["torques"][s], "gazes_deg": seq["gazes_deg"][s],
                                "times_s": seq["times_s"][s]}))
        for _ in range(blocks):
            a = json.loads(ws.recv(timeout=300))
            stats.status("ws:" + a["type"] + (":" + a["error"] if a["type"] == "error" else ""))


ATTACKS: dict[str, Callable[[Any, Stats], None]] = {
    "inline_models": inline_models, "tiny_torques": tiny_torques, "compare_recruitment": compare_recruitment,
    "parallel_recruitment": parallel_recruitment, "ws_flood": ws_flood, "big_bodies": big_bodies,
    "sequence_whole": sequence_whole, "recording": recording, "temporal_stream": temporal_stream,
}


def run_attacks(names: list[str] | None = None) -> int:
    """Run the attacks on a fresh server, print one table row each; 0 when every goal is met."""
    from tests.service.conftest import Healthz, start_live_server

    names = names or list(ATTACKS)
    rows, ok = [], True
    with tempfile.TemporaryDirectory() as tmp:
        server = start_live_server(Path(tmp))
        try:
            with httpx.Client(base_url=server.url, headers=server.headers, timeout=120) as c:
                c.post("/v1/allocate/batch", json={"torques": [[0, 0, 3]] * 3000})  # a warm solver process
            time.sleep(1.0)
            rss0 = tree_rss(server.process.pid)
            for name in names:
                stats, peak = Stats(), [0]
                done = threading.Event()

                def sample(peak=peak, done=done) -> None:
                    while not done.wait(0.2):
                        peak[0] = max(peak[0], tree_rss(server.process.pid))

                sampler = threading.Thread(target=sample, daemon=True)
                sampler.start()
                t0 = time.monotonic()
                with Healthz(server.url) as hz:
                    ATTACKS[name](server, stats)
                elapsed = time.monotonic() - t0
                done.set()
                sampler.join()
                time.sleep(1.0)
                grown = tree_rss(server.process.pid) - rss0
                # 503 server_busy (Retry-After) is the documented refusal when every solver process is busy,
                # counted apart; 5xx are the failures (500, 504, …).
                n5 = sum(v for k, v in stats.statuses.items() if isinstance(k, int) and k >= 500 and k != 503)
                n503 = stats.statuses.get(503, 0)
                n = sum(stats.statuses.values())
                bad_transport = sum(v for k, v in stats.statuses.items() if str(k).startswith("transport"))
                good = (n5 == 0 and bad_transport == 0 and hz.failures == 0 and hz.worst < 0.3
                        and grown < 100 * 2**20 and stats.wrong == 0)
                ok &= good
                st = ", ".join(f"{k}×{v}" for k, v in sorted(stats.statuses.items(), key=str))
                rows.append((name, n, n5, n503, hz.worst, grown, peak[0] - rss0, stats.wrong, stats.checked, elapsed))
                print(f"{name:22} {n:6d} requests/messages  5xx {n5} (503 busy {n503})  /healthz worst {hz.worst:.3f} s "
                      f"({len(hz.times)} polls, {hz.failures} failed)  memory {grown / 2**20:+.0f} MiB after, peak "
                      f"{(peak[0] - rss0) / 2**20:+.0f} MiB  wrong-optimal {stats.wrong}/{stats.checked}  "
                      f"{elapsed:.0f} s  [{st}]", flush=True)
                for note in stats.notes[:8]:
                    print("    ", note)
        finally:
            code = server.stop()
        log = server.log()
    print(f"server exit {code}, {'no traceback' if 'Traceback' not in log else 'TRACEBACK in the server log'}")
    print(f"load average at the end: {', '.join(f'{x:.1f}' for x in psutil.getloadavg())}")
    print("| attack | requests | 5xx | 503 busy | worst /healthz s | memory after MiB | peak MiB | wrong optimal / checked | s |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for name, n, n5, n503, worst, grown, peak, wrong, checked, el in rows:
        print(f"| `{name}` | {n} | {n5} | {n503} | {worst:.3f} | {grown / 2**20:+.0f} | {peak / 2**20:+.0f} | "
              f"{wrong} / {checked} | {el:.0f} |")
    ok &= code == 0 and "Traceback" not in log
    print("attacks: OK" if ok else "attacks: goals NOT all met")
    return 0 if ok else 1
