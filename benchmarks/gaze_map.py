"""The field-of-gaze map (``eye-alloc map``, :func:`allocator.comparison.gaze_field`), side by side.

One run: the default 41 × 41 grid (−40…40° in 2° steps), the hold torque kφ at each gaze, for
``nonnegative_qp`` and ``min_activation``:

* ``gaze_field`` — one ``allocate_batch`` call with a gaze per row, plus the attainability margins;
* baseline — the same grid answered one gaze at a time, ``allocator.allocate(T, gaze=...)`` per gaze
  (what a script looping over gazes does), timed on a sample of gazes and scaled to the grid;
* the whole ``eye-alloc map`` output (numbers, five PNG maps, manifest) written once.

Issue 24's target: 41 × 41 gazes in ≤ 2 s (the field itself; the PNGs are timed apart).
"""

from __future__ import annotations

import tempfile
import time

import numpy as np

__all__ = ["section", "section_markdown", "TARGET_S"]

#: Issue 24: a 41 × 41 field of gaze in at most this many seconds.
TARGET_S = 2.0


def section(ctx: dict | None = None) -> dict:
    from allocator import EyeModel, allocate
    from allocator.comparison import gaze_field, write_gaze_field

    log = (ctx or {}).get("log", print)
    quick = (ctx or {}).get("quick", False)
    model = EyeModel.default()
    out: dict = {}
    for strategy in ("nonnegative_qp", "min_activation"):
        gaze_field(strategy=strategy, model=model, horizontal_deg=[0, 1], vertical_deg=[0, 1])  # warm caches
        best = np.inf
        for _ in range(2 if quick else 5):
            t0 = time.perf_counter()
            f = gaze_field(strategy=strategy, model=model)
            best = min(best, time.perf_counter() - t0)
        sample = np.arange(0, f.status.size, 17 if quick else 7)
        H, V = np.meshgrid(f.horizontal_deg, f.vertical_deg)
        hv, vv, T = H.ravel()[sample], V.ravel()[sample], f.torque.reshape(-1, 3)[sample]
        t0 = time.perf_counter()
        for k in range(sample.size):
            allocate(T[k], strategy=strategy, model=model, gaze={"horizontal_deg": hv[k], "vertical_deg": vv[k]})
        loop = (time.perf_counter() - t0) / sample.size * f.status.size
        out[strategy] = {"gazes": int(f.status.size), "field_s": best, "loop_s": loop, "speedup": loop / best,
                         "target_s": TARGET_S, "met": bool(best <= TARGET_S), "statuses": f.status_counts()}
        log(f"gaze map {strategy}: 41×41 in {best:.3f} s (target ≤ {TARGET_S:g} s); one allocate() per gaze "
            f"{loop:.2f} s ({loop / best:.1f}× slower)")
    with tempfile.TemporaryDirectory() as d:
        f = gaze_field(model=model)
        t0 = time.perf_counter()
        write_gaze_field(f, d)
        out["write_s"] = time.perf_counter() - t0
    log(f"gaze map: writing numbers + 5 PNG maps + manifest {out['write_s']:.2f} s")
    return out


def section_markdown(res: dict) -> list[str]:
    lines = ["", "## Field of gaze (`eye-alloc map`, 41 × 41 hold torques)", "",
             "| strategy | field (s) | target | met | one `allocate()` per gaze (s) | speed-up |", "|---|---|---|---|---|---|"]
    for s in ("nonnegative_qp", "min_activation"):
        r = res.get(s)
        if r:
            lines.append(f"| `{s}` | {r['field_s']:.3f} | ≤ {r['target_s']:g} | {'yes' if r['met'] else 'no'} | "
                         f"{r['loop_s']:.2f} | {r['speedup']:.1f}× |")
    if "write_s" in res:
        lines += ["", f"Writing the numbers, five PNG maps and the manifest: {res['write_s']:.2f} s."]
    return lines


if __name__ == "__main__":  # pragma: no cover
    section()
