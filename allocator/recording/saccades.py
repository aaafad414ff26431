"""Saccades detected on the processed speed, and the main sequence.

A saccade is a run of at least ``min_duration_ms`` = 8 ms of samples, inside one segment, whose angular
speed |ω| exceeds ``threshold_deg_s`` = 30 deg/s — the velocity threshold of EyeLink's own parser in
its default ("cognitive") configuration (SR Research, EyeLink 1000 User Manual). Its amplitude is the
angle between the lines of sight at its first and last sample (deg); its peak speed the largest |ω|
(deg/s). The **agonist** is the rectus pulling the way the eye moves: for a mostly horizontal saccade
the LR when the eye abducts and the MR when it adducts, for a mostly vertical one the SR up and the IR
down. Its *extra* tension is its peak during the saccade minus the larger of its tensions at the
fixations just before and after (the pulse above the step).
"""

from __future__ import annotations

import numpy as np

__all__ = ["detect_saccades", "THRESHOLD_DEG_S", "MIN_DURATION_MS"]

#: EyeLink parser's default velocity threshold (deg/s).
THRESHOLD_DEG_S = 30.0
#: Shortest saccade kept (ms).
MIN_DURATION_MS = 8.0


def _direction(h_deg: np.ndarray, v_deg: np.ndarray) -> np.ndarray:
    h, v = np.radians(h_deg), np.radians(v_deg)
    return np.stack([-np.cos(v) * np.sin(h), np.cos(v) * np.cos(h), np.sin(v)], axis=-1)


def detect_saccades(t: np.ndarray, speed_deg_s: np.ndarray, h_deg: np.ndarray, v_deg: np.ndarray,
                    segments: list[tuple[int, int]], tensions: np.ndarray | None, muscles: tuple[str, ...],
                    threshold_deg_s: float = THRESHOLD_DEG_S, min_duration_ms: float = MIN_DURATION_MS) -> list[dict]:
    """One dict per saccade: start/end index and time (s), amplitude (deg), peak speed (deg/s), the
    agonist and its peak and extra tension (N) when ``tensions`` (N, n) N is given."""
    out: list[dict] = []
    for a, b in segments:
        fast = speed_deg_s[a:b] > threshold_deg_s
        if not fast.any():
            continue
        d = np.diff(np.concatenate([[0], fast.astype(np.int8), [0]]))
        for s, e in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)):
            i0, i1 = a + int(s), a + int(e) - 1
            if (t[i1] - t[i0]) * 1000.0 < min_duration_ms or i0 == a or i1 == b - 1:
                continue  # too short, or cut by a segment edge (its start or end is not seen)
            d0, d1 = _direction(h_deg[i0], v_deg[i0]), _direction(h_deg[i1], v_deg[i1])
            amp = float(np.degrees(np.arccos(np.clip(d0 @ d1, -1.0, 1.0))))
            dh, dv = h_deg[i1] - h_deg[i0], v_deg[i1] - v_deg[i0]
            rec = {"start_index": i0, "end_index": i1, "start_s": float(t[i0]), "end_s": float(t[i1]),
                   "amplitude_deg": amp, "peak_speed_deg_s": float(np.max(speed_deg_s[i0:i1 + 1])),
                   "horizontal_deg": float(dh), "vertical_deg": float(dv)}
            if abs(dh) >= abs(dv):
                ag = "MR" if dh > 0 else "LR"
            else:
                ag = "SR" if dv > 0 else "IR"
            if tensions is not None and ag in muscles:
                k = muscles.index(ag)
                seg = tensions[i0:i1 + 1, k]
                # Fixation levels: the 20 ms before and after (within the segment).
                j0 = max(a, int(np.searchsorted(t, t[i0] - 0.020)))
                j1 = min(b, int(np.searchsorted(t, t[i1] + 0.020, "right")))
                pre = tensions[j0:i0, k]
                post = tensions[i1 + 1:j1, k]
                base = max(float(np.mean(pre)) if pre.size else -np.inf, float(np.mean(post)) if post.size else -np.inf)
                rec.update(agonist=ag, peak_agonist_tension_N=float(np.max(seg)),
                           extra_agonist_tension_N=float(np.max(seg) - base) if np.isfinite(base) else float("nan"))
            out.append(rec)
    return out
