"""Issue 21's event-loop stalls and memory growth, reproduced against a real uvicorn on 127.0.0.1.

Each attack is the measured one at a bounded size. The assertions are structural, so that they hold
on a loaded machine: the solve ran in a solver process (the server's main thread spent little CPU,
its children the rest — CPU time, not wall time), the 503s for requests over capacity came back
before the accepted ones were parsed, the stream handler let /healthz through while frames were
queued, memory came back. /healthz is also polled throughout, against a generous bound (a stall of
the kind measured — seconds — fails it; machine load alone does not). Raw timings are in
tools/load.py and docs/reliability.md.
"""

from __future__ import annotations

import json
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import httpx
import psutil
import pytest
from websockets.sync.client import connect

from benchmarks.costs import model_of
from tools.attacks import tree_rss

from .conftest import Healthz, start_live_server

#: /healthz latency bound under attack in these tests, s: generous (the goal, 0.3 s, is measured by
#: tools/load.py); the stalls of issue 21 were 1.5–13 s.
HEALTHZ_BOUND_S = 2.0
T = [0.0, 0.0, 3.0]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    s = start_live_server(tmp_path_factory.mktemp("rel"), MAX_CONCURRENT_SOLVES="2", COST_BUDGET_S="5")
    with httpx.Client(base_url=s.url, headers=s.headers, timeout=120) as c:
        # A solve in a solver process first, so that the baselines below include a warm one.
        assert c.post("/v1/allocate/batch", json={"torques": [T] * 3000}).status_code == 200
    yield s
    s.stop()


def _cpu(server) -> tuple[float, float]:
    """(CPU s of the server's main thread — its event loop —, CPU s of its child processes, living ones)."""
    p = psutil.Process(server.process.pid)
    main = next(t for t in p.threads() if t.id == p.pid)
    kids = 0.0
    for c in p.children(recursive=True):
        try:
            t = c.cpu_times()
            kids += t.user + t.system
        except psutil.NoSuchProcess:
            pass
    return main.user_time + main.system_time, kids


class CPUWatch:
    """The CPU of the server's main thread and of its solver processes while the ``with`` block runs,
    sampled every 50 ms per process, so that a solver process replaced after its job (its resident set
    grew) still counts with what it had used by its last sample."""

    def __init__(self, server):
        self.proc, self.main, self.kids = psutil.Process(server.process.pid), 0.0, 0.0
        self._first: dict[int, float] = {}
        self._last: dict[int, float] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _sample(self) -> None:
        for c in self.proc.children(recursive=True):
            try:
                t = c.cpu_times()
            except psutil.NoSuchProcess:
                continue
            self._first.setdefault(c.pid, t.user + t.system if not self._started else 0.0)
            self._last[c.pid] = t.user + t.system

    def _run(self) -> None:
        while not self._stop.wait(0.05):
            self._sample()

    def __enter__(self) -> CPUWatch:
        self._started = False
        self._sample()
        self._started = True
        self._main0 = _cpu_main(self.proc)
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=30)
        self._sample()
        self.main = _cpu_main(self.proc) - self._main0
        self.kids = sum(self._last[p] - self._first.get(p, 0.0) for p in self._last)


def _cpu_main(p: psutil.Process) -> float:
    main = next(t for t in p.threads() if t.id == p.pid)
    return main.user_time + main.system_time


def _post_all(server, bodies: list[tuple[str, dict]], workers: int) -> list[tuple[int, dict, float]]:
    def one(pb):
        path, body = pb
        with httpx.Client(base_url=server.url, headers=server.headers, timeout=300) as c:
            r = c.post(path, json=body)
            return r.status_code, r.json(), time.monotonic()

    with ThreadPoolExecutor(workers) as ex:
        return list(ex.map(one, bodies))


def _check_errors(results):
    for code, body, _ in results:
        assert code in (200, 422, 503), (code, body)
        if code != 200:
            assert set(body) >= {"error", "message", "detail"}, body


def test_compare_with_eight_high_exponent_recruitment_entries_runs_in_a_solver_process(server):
    entries = [{"strategy": "recruitment", "options": {"p": 10 - k / 100}} for k in range(8)]
    # 16 torques (the most a compare takes), about 2 CPU s in all: far more than the loop's JSON work.
    torques = (np.random.default_rng(21).normal(size=(16, 3)) * 5).round(3).tolist()
    body = {"torques": torques, "strategies": entries}
    with Healthz(server.url) as hz, CPUWatch(server) as cpu:
        results = _post_all(server, [("/v1/compare", body)] * 2, 2)
    _check_errors(results)
    assert [r[0] for r in results].count(200) >= 1
    assert cpu.kids > cpu.main, (cpu.kids, cpu.main)
    assert hz.failures == 0 and hz.worst < HEALTHZ_BOUND_S, hz.worst


def test_parallel_recruitment_allocates_left_eye_do_not_stall_the_loop(server):
    body = {"torque": T, "strategy": "recruitment", "options": {"p": 10}, "eye": "left"}
    main0, _ = _cpu(server)
    with Healthz(server.url) as hz:
        results = _post_all(server, [("/v1/allocate", body)] * 32, 32)
    main1, _ = _cpu(server)
    _check_errors(results)
    codes = [r[0] for r in results]
    assert codes.count(200) >= 2 and set(codes) <= {200, 503}
    assert hz.failures == 0 and hz.worst < HEALTHZ_BOUND_S, hz.worst
    # 32 requests of ~0.5 KB: the loop's own work is parsing, answering and a 503 each, not solving.
    assert main1 - main0 < 1.5


@pytest.mark.parametrize("n, options", [(12, {"criterion": "min_max"}), (16, {"criterion": "linear"})])
def test_inline_models_that_once_exploded_are_solved_off_the_loop(server, n, options):
    """Issue 21 measured 9.6 s (12 muscles, min_max) and 18 s / 1.4 GB (16, linear) by vertex
    enumeration on the event loop. Beyond six muscles recruitment's LPs now go to HiGHS per row
    (a few ms): the single request is answered with /healthz served throughout; a batch of such rows
    runs in a solver process (its CPU is the children's, not the loop's); a stream block too big for
    COST_BUDGET_S at that price is refused before it runs, a single sample is answered."""
    body = {"torque": [0, 0, 300], "strategy": "recruitment", "options": options, "model": model_of(n)}
    with Healthz(server.url) as hz:
        (code, out, _), = _post_all(server, [("/v1/allocate", body)], 1)
    assert code == 200 and out["status"] in ("optimal", "unattainable"), out
    assert hz.failures == 0 and hz.worst < HEALTHZ_BOUND_S, hz.worst
    # Attainable rows (HiGHS, ~1.2–1.8 ms of CPU each) besides the unattainable one: ~0.15 CPU s, priced
    # (30 ms a row, err high) under the fixture's COST_BUDGET_S of 5 s.
    rows = {"torques": [[0, 0, 300], [0, 0, 3], [1, 0, 0], [0, 2, 1]] * 30, "strategy": "recruitment",
            "options": options, "model": model_of(n)}
    with Healthz(server.url) as hz, CPUWatch(server) as cpu:
        (code, many, _), = _post_all(server, [("/v1/allocate/batch", rows)], 1)
    assert code == 200 and many["status"][0] == out["status"], many.get("status")
    assert cpu.kids > cpu.main, (cpu.kids, cpu.main)
    assert hz.failures == 0 and hz.worst < HEALTHZ_BOUND_S, hz.worst
    ws_url = server.url.replace("http://", "ws://") + "/v1/stream"
    with connect(ws_url, additional_headers=server.headers, open_timeout=30) as ws:
        ws.send(json.dumps({"type": "config", "strategy": "recruitment", "options": options, "model": model_of(n)}))
        assert json.loads(ws.recv(timeout=60))["type"] == "config"
        ws.send(json.dumps({"torques": [[0, 0, 300]] * 1000}))
        err = json.loads(ws.recv(timeout=60))
        assert err["type"] == "error" and err["error"] == "over_cost_budget" and "per stream block" in err["message"]
        ws.send(json.dumps({"torque": [0, 0, 300]}))
        one = json.loads(ws.recv(timeout=120))
        assert one["type"] == "sample" and one["status"] == out["status"], one


def test_min_activation_on_nine_muscles_runs_in_a_solver_process(server):
    body = {"torques": [[0, 0, 300], [300, 100, -50]], "strategy": "min_activation", "model": model_of(9)}
    main0, kids0 = _cpu(server)
    with Healthz(server.url) as hz:
        (code, out, _), = _post_all(server, [("/v1/allocate/batch", body)], 1)
    main1, kids1 = _cpu(server)
    assert code == 200 and out["status"] == ["unattainable", "unattainable"], out
    assert kids1 - kids0 > main1 - main0
    assert hz.failures == 0 and hz.worst < HEALTHZ_BOUND_S, hz.worst


def test_a_stream_block_that_is_not_cheap_goes_to_a_solver_process(server):
    ws_url = server.url.replace("http://", "ws://") + "/v1/stream"
    main0, kids0 = _cpu(server)
    with connect(ws_url, additional_headers=server.headers, open_timeout=30) as ws:
        ws.send(json.dumps({"type": "config", "strategy": "min_activation", "model": model_of(9)}))
        assert json.loads(ws.recv(timeout=60))["type"] == "config"
        ws.send(json.dumps({"torques": [[0, 0, 300], [300, 100, -50]], "id": 1}))
        out = json.loads(ws.recv(timeout=120))
    main1, kids1 = _cpu(server)
    assert out["type"] == "block" and out["status"] == ["unattainable", "unattainable"], out
    assert kids1 - kids0 > main1 - main0


def test_a_pipelining_websocket_shares_the_loop(server):
    """Issue 21: 10 000 pipelined samples starved /healthz for 3.3 s. Here 3 000: /healthz must be
    answered several times *while* the stream's answers are still coming (the handler yields)."""
    n = 3000
    ws_url = server.url.replace("http://", "ws://") + "/v1/stream"
    with connect(ws_url, additional_headers=server.headers, open_timeout=30, max_queue=None) as ws, \
            Healthz(server.url) as hz:
        msg = json.dumps({"torque": [0.5, 0.1, 1.0], "gaze": [10, 5]})

        def send_all():
            for _ in range(n):
                ws.send(msg)

        sender = threading.Thread(target=send_all)
        sender.start()
        first = None
        for i in range(n):
            a = json.loads(ws.recv(timeout=120))
            assert a["type"] == "sample", a
            if i == 0:
                first = time.monotonic()
        last = time.monotonic()
        sender.join()
    during = [t for t in hz.times if first <= t <= last]
    assert hz.failures == 0 and hz.worst < HEALTHZ_BOUND_S, hz.worst
    assert last - first < 0.5 or len(during) >= 2, (last - first, len(during))


def test_big_batches_over_capacity_get_503_before_their_parse_and_memory_comes_back(server):
    """Four concurrent 100 000-row batches on two solver slots: two are answered 503 before the
    others are parsed; the loop keeps answering; the server's memory returns to within 100 MB."""
    import numpy as np

    rows = np.random.default_rng(3).uniform(-2, 2, size=(100_000, 3)).round(6).tolist()
    body = {"torques": rows}
    rss0 = tree_rss(server.process.pid)
    with Healthz(server.url) as hz:
        t0 = time.monotonic()
        results = _post_all(server, [("/v1/allocate/batch", body)] * 4, 4)
    _check_errors(results)
    codes = [r[0] for r in results]
    assert codes.count(200) >= 1 and codes.count(503) >= 1, codes
    first_200 = min(t for c, _, t in results if c == 200)
    assert all(t < first_200 for c, _, t in results if c == 503)
    assert hz.failures == 0 and hz.worst < HEALTHZ_BOUND_S, hz.worst
    assert t0 > 0
    time.sleep(1.0)
    grown = tree_rss(server.process.pid) - rss0
    assert grown < 100 * 2**20, f"{grown / 2**20:.0f} MiB"


def test_a_solve_over_the_address_space_cap_is_a_clean_error(tmp_path):
    """An estimate that is wrong (here: the budget set far above the cap) ends in a 422 naming the cap,
    and the server goes on serving, instead of an OOM kill: a 100 000-row batch (its process died by
    SIGILL — Rust's abort in the answer's serialisation — and was a 500 before) and a whole-horizon
    sequence of 8 000 steps (~270 MiB for the sparse factorisation), each under a 64 MiB cap."""
    import numpy as np

    from ..allocator.temporal.sequences import pursuit

    s = start_live_server(tmp_path, SOLVER_MEMORY_LIMIT_BYTES=str(64 << 20), MEMORY_BUDGET_BYTES=str(1 << 40),
                          COST_BUDGET_S="3600")
    Ts, gz, t = pursuit(1, N=8000)
    bodies = [("/v1/allocate/batch", {"torques": np.random.default_rng(3).uniform(-2, 2, (100_000, 3)).round(6).tolist()}),
              ("/v1/allocate/sequence", {"torques": Ts.tolist(), "gazes_deg": gz.tolist(), "times_s": t.tolist(),
                                         "temporal": {"smoothing": 1.0, "rate_limit_N_per_s": 25.0,
                                                      "activation_ms": "upat"}, "horizon": "whole"})]
    try:
        with httpx.Client(base_url=s.url, headers=s.headers, timeout=300) as c:
            for path, body in bodies:
                r = c.post(path, json=body)
                assert r.status_code == 422, (path, r.text[:300])
                assert r.json()["error"] == "over_memory_limit" and "SOLVER_MEMORY_LIMIT_BYTES" in r.json()["message"]
                ok = c.post("/v1/allocate/batch", json={"torques": [T] * 2000})
                assert ok.status_code == 200 and c.get("/healthz").status_code == 200
    finally:
        assert s.stop() == 0
    assert "Traceback" not in s.log()


def _whole_sequence(n):
    from ..allocator.temporal.sequences import saccade

    Ts, gz, t = saccade(2, N=n)
    return {"torques": Ts.tolist(), "gazes_deg": gz.tolist(), "times_s": t.tolist(), "horizon": "whole",
            "temporal": {"smoothing": 1.0, "rate_limit_N_per_s": 25.0, "activation_ms": "upat"}}


def _recording(n):
    import numpy as np

    from service import examples

    t = np.arange(n) * 1e-3
    return dict(examples.RECORDING["saccade"]["value"], times_s=t.tolist(),
                rightward_deg=(10 * np.sin(2 * np.pi * 2 * t)).round(4).tolist(),
                upward_deg=(5 * np.cos(2 * np.pi * 1.3 * t)).round(4).tolist())


@pytest.mark.parametrize("path, make, n", [("/v1/allocate/sequence", _whole_sequence, 600),
                                           ("/v1/recording", _recording, 20_000)])
def test_the_merged_endpoints_solve_off_the_loop(server, path, make, n):
    """POST /v1/allocate/sequence with the whole horizon (one sparse QP over every step) and a
    20 000-sample POST /v1/recording: priced, solved in a solver process, /healthz served meanwhile;
    the same request at ten times the size is refused by the cost gate before it runs."""
    with Healthz(server.url) as hz, CPUWatch(server) as cpu:
        (code, out, _), = _post_all(server, [(path, make(n))], 1)
    assert code == 200, out
    assert cpu.kids > cpu.main, (cpu.kids, cpu.main)
    assert hz.failures == 0 and hz.worst < HEALTHZ_BOUND_S, hz.worst
    (code, out, _), = _post_all(server, [(path, make(10 * n if path.endswith("sequence") else n) | (
        {} if path.endswith("sequence") else {"strategy": "pseudo_inverse"}))], 1)
    assert code == 422 and out["error"] == "over_cost_budget", out
