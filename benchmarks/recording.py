"""A real 2-minute, 1 kHz EyeLink recording end to end (``eye-alloc recording``'s path); optional section.

Workload: ``eyelinkio``'s ``test_2_raw.edf`` (EyeLink 1000, 1000 Hz, left eye, 124.7 s, 19 blinks).
Stages timed in one run: read (the EDF API through eyelinkio), ``process_recording`` (segments,
differentiation, torques, allocation; validation off and on; the temporal allocation per segment,
:data:`TEMPORAL`; a tonic floor, i.e. per-sample boxes in one batch), writing the tables (Parquet +
CSV), the ``.sto`` and the plots. Target: read + process ≤ 10 s (issue 23). Ratios: each stage against the
recording's own duration (real-time factor) and against the allocation alone.

``python -m benchmarks.recording [--quick] [--figure]``: ``--quick`` takes the first 20 s;
``--figure`` writes docs/recording-filter.png (peak saccade velocity against the tracker's own, per
Savitzky–Golay window, on both 1000 Hz test files) — the evidence for the default window.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

__all__ = ["available", "section", "section_markdown", "filter_figure"]

TARGET_S = 10.0
#: The temporal stage: each segment one causal sequence, smoothed, with UPAT activation dynamics.
TEMPORAL = {"smoothing": 1.0, "activation_ms": "upat"}


def available() -> bool:
    try:
        import eyelinkio  # noqa: F401
    except ImportError:
        return False
    return True


def _file(name: str) -> str:
    import eyelinkio

    return os.path.join(os.path.dirname(eyelinkio.__file__), "tests", "data", name)


def _head(rec, seconds: float):
    from allocator.recording import Recording

    k = rec.times_s < seconds
    s = rec.saccades[:, 1] < seconds
    return Recording(times_s=rec.times_s[k], rightward_deg=rec.rightward_deg[k], upward_deg=rec.upward_deg[k],
                     eye=rec.eye, sample_rate_hz=rec.sample_rate_hz, blinks=rec.blinks[rec.blinks[:, 1] < seconds],
                     saccades=rec.saccades[s], saccade_peak_deg_s=rec.saccade_peak_deg_s[s], source=rec.source)


def section(ctx: dict | None = None) -> dict:
    from allocator.recording import process_recording, read_recording

    quick = bool((ctx or {}).get("quick"))
    log = (ctx or {}).get("log", print)
    head = _head(read_recording(_file("test_2_raw.edf")), 1.0)
    process_recording(head, validate=False)  # compile kernels
    process_recording(head, validate=False, temporal=TEMPORAL)  # and the causal sequence's
    t0 = time.perf_counter()
    rec = read_recording(_file("test_2_raw.edf"))
    t_read = time.perf_counter() - t0
    if quick:
        rec = _head(rec, 20.0)
    t0 = time.perf_counter()
    r = process_recording(rec, validate=False)
    t_proc = time.perf_counter() - t0
    t0 = time.perf_counter()
    process_recording(rec, validate=True)
    t_proc_val = time.perf_counter() - t0
    t0 = time.perf_counter()
    rt = process_recording(rec, validate=False, temporal=TEMPORAL)
    t_temporal = time.perf_counter() - t0
    t0 = time.perf_counter()
    process_recording(rec, validate=False, physiology={"tonic_activation": "collins1975"})
    t_tonic = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        r.write(d, plots=False, formats=("parquet", "csv"))
        t_tables = time.perf_counter() - t0
        t0 = time.perf_counter()
        r.write(Path(d) / "s", plots=False, formats=("sto",))
        t_sto = time.perf_counter() - t0
        t0 = time.perf_counter()
        r.write(Path(d) / "p", plots=True, formats=())
        t_plots = time.perf_counter() - t0
    alloc = r.manifest["timing_s"]["allocate"]
    out = {"duration_s": rec.duration_s, "samples": rec.n_samples, "read_s": t_read, "process_s": t_proc,
           "process_with_validation_s": t_proc_val, "allocate_s": alloc, "tables_s": t_tables, "sto_s": t_sto,
           "plots_s": t_plots, "read_plus_process_s": t_read + t_proc, "target_s": TARGET_S, "quick": quick,
           "process_temporal_s": t_temporal, "allocate_temporal_s": rt.manifest["timing_s"]["allocate"],
           "process_tonic_floor_s": t_tonic,
           # the CLI's work in one process (read, process with validation, every file and plot), without start-up
           "end_to_end_s": t_read + t_proc_val + t_tables + t_sto + t_plots}
    log(f"recording: {rec.n_samples} samples ({rec.duration_s:.1f} s): read {t_read:.2f} s, process {t_proc:.2f} s "
        f"(allocation {alloc:.2f} s = {alloc / t_proc:.0%}), +validation {t_proc_val:.2f} s, tables {t_tables:.2f} s, "
        f".sto {t_sto:.2f} s, plots {t_plots:.2f} s; read+process {t_read + t_proc:.2f} s "
        f"= {(t_read + t_proc) / rec.duration_s:.3f}× real time (target ≤ {TARGET_S:g} s for 2 min); "
        f"temporal {TEMPORAL} {t_temporal:.2f} s, tonic floor {t_tonic:.2f} s; end to end "
        f"{t_read + t_proc_val + t_tables + t_sto + t_plots:.2f} s")
    return out


def section_markdown(res: dict) -> list[str]:
    return ["## A tracker recording end to end", "",
            f"{res['samples']} samples ({res['duration_s']:.1f} s at 1 kHz, eyelinkio test_2_raw.edf"
            f"{', quick: first 20 s' if res['quick'] else ''}).", "",
            "| stage | s | × real time |", "|---|---|---|"] + [
        f"| {k} | {res[k]:.2f} | {res[k] / res['duration_s']:.4f} |"
        for k in ("read_s", "process_s", "allocate_s", "process_with_validation_s", "process_temporal_s",
                  "allocate_temporal_s", "process_tonic_floor_s", "tables_s", "sto_s", "plots_s",
                  "read_plus_process_s", "end_to_end_s")] + [
        "", f"Target: read + process ≤ {res['target_s']:g} s (end_to_end_s: read, process with validation, "
        "tables, .sto and plots, the CLI's work without its start-up)."]


def filter_figure(path: str | Path = "docs/recording-filter.png", windows=(5, 10, 15, 20, 30)) -> Path:
    """Median ratio of our peak speed to the tracker's peak velocity per saccade, and still-eye noise,
    against the Savitzky–Golay window, on both eyelinkio 1000 Hz files."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    from allocator.recording import process_recording, read_recording

    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for name in ("test_2_raw.edf", "test_raw.edf"):
        rec = read_recording(_file(name))
        med, noise = [], []
        for w in windows:
            r = process_recording(rec, validate=False, filter={"window_ms": float(w)})
            ratios = []
            for s in r.saccades:
                if s["amplitude_deg"] < 3:
                    continue
                j = np.flatnonzero((rec.saccades[:, 0] <= s["end_s"]) & (rec.saccades[:, 1] >= s["start_s"]))
                if j.size == 1:
                    ratios.append(s["peak_speed_deg_s"] / rec.saccade_peak_deg_s[j[0]])
            med.append(float(np.median(ratios)) if ratios else np.nan)
            noise.append(float(np.nanmedian(r.speed_deg_s[r.segment >= 0])))
            print(name, w, "ms: median peak ratio", med[-1], "over", len(ratios), "saccades ≥ 3°; still-eye", noise[-1])
        ax[0].plot(windows, med, marker="o", label=name)
        ax[1].plot(windows, noise, marker="o", label=name)
    ax[0].axhline(1.0, color="k", lw=0.5)
    ax[0].set_xlabel("Savitzky–Golay window (ms), order 2")
    ax[0].set_ylabel("median peak speed / tracker's peak velocity")
    ax[0].legend(fontsize=8)
    ax[1].set_xlabel("Savitzky–Golay window (ms), order 2")
    ax[1].set_ylabel("median |ω| over all valid samples (deg/s)")
    fig.suptitle("saccades ≥ 3°: peak velocity kept by the filter (1 = the tracker's own)")
    p = Path(path)
    fig.savefig(p, dpi=110, metadata={"Software": None})
    plt.close(fig)
    return p


if __name__ == "__main__":  # pragma: no cover
    if "--figure" in sys.argv:
        print(filter_figure())
    else:
        print("\n".join(section_markdown(section({"quick": "--quick" in sys.argv}))))
