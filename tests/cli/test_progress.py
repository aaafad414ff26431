"""Progress of the long CLI runs: rows (not calls) for `compare`, steps for `simulate`, and the writing
phases after them; the library reports through one signature ``progress(done, total, what)``."""

from __future__ import annotations

import io

from rich.console import Console

import allocator
from allocator.cli._progress import Progress
from allocator.cli.compare import _AllocationRows
from allocator.comparison import random_requests, write_comparison
from allocator.dynamics import primitive_motion, simulate


class _Seen:
    def __init__(self):
        self.calls = []

    def __call__(self, done, total, what):
        self.calls.append((done, total, what))

    def phase(self, what):
        self.calls.append((None, None, what))


def test_compare_calls_become_rows_in_order_with_the_running_strategy():
    seen = _Seen()
    rows = _AllocationRows(seen, ["a", "b"], n_rows=10, partitions=3, dask=False)
    for done in range(7):  # 2 strategies × 3 blocks (4, 3, 3 rows), reported as the library does
        rows(done, 6, "")
    assert [c[0] for c in seen.calls] == [0, 4, 7, 10, 14, 17, 20]
    assert {c[1] for c in seen.calls} == {20}
    assert [c[2].rsplit(" · ", 1)[1] for c in seen.calls] == ["a", "a", "a", "b", "b", "b", "done"]


def test_compare_and_write_report_rows(tmp_path):
    model = allocator.EyeModel.named("miller_demer")
    req = random_requests(25, seed=3, model=model)
    calls = []
    c = allocator.compare(req, ["pseudo_inverse", "nonnegative_qp"], model=model, partitions=2,
                          progress=lambda d, t, w: calls.append((d, t)))
    assert calls == [(0, 4), (1, 4), (2, 4), (3, 4), (4, 4)]
    seen = _Seen()
    write_comparison(c, tmp_path, progress=seen)
    csv = [(d, t) for d, t, w in seen.calls if w == "writing results.csv · rows"]
    assert csv[0] == (0, 50) and csv[-1] == (50, 50)
    assert [(d, t) for d, t, w in seen.calls if w == "writing results.parquet · rows"] == [(0, 50), (50, 50)]
    plots = [w for d, t, w in seen.calls if w.startswith("plots · ")]
    assert plots == ["plots · tensions.png", "plots · residuals.png", "plots · active_count.png",
                     "plots · attainable_set.png", "plots · done"]


def test_simulate_reports_steps():
    calls = []
    traj = primitive_motion("adduction", dt_s=1e-3, duration_s=0.25)
    simulate(traj, progress=lambda d, t, w: calls.append((d, t)))
    assert calls == [(0, 250), (100, 250), (200, 250), (250, 250)]


def test_the_bar_stays_off_a_pipe(monkeypatch):
    # Not a terminal (pytest captures stderr): nothing is drawn, every call is a no-op.
    p = Progress(enabled=True)
    assert not p.active
    p(1, 2, "x")
    p.phase("y")
    p.close()


def test_the_bar_shows_rows_rate_and_eta_on_a_terminal(monkeypatch):
    buf = io.StringIO()
    console = Console(file=buf, force_terminal=True, width=120)
    monkeypatch.setattr("allocator.cli._progress.Console", lambda stderr: console)
    p = Progress(enabled=True, delay_s=0.0)
    try:
        p(0, 1000, "allocating · rows · nonnegative_qp")
        p(500, 1000, "allocating · rows · nonnegative_qp")
        p._bar.refresh()
        task = p._bar.tasks[0]
        assert (task.completed, task.total, task.description) == (500, 1000, "allocating · rows · nonnegative_qp")
        p.phase("writing results.parquet")
        assert p._bar.tasks[0].total is None and len(p._bar.tasks) == 1
    finally:
        p.close()
    assert "ETA" in buf.getvalue() and "/1000" in buf.getvalue()
