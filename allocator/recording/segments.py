"""Valid segments of a recording: gaps and blinks are never interpolated across.

A sample is excluded when (reason codes in :data:`REASONS`, the first that applies wins)

* ``missing``: its gaze is NaN (blink, track loss);
* ``beyond_limit``: a gaze angle exceeds the library's gaze limit (±50°, :mod:`allocator._limits`);
* ``blink``: it lies inside a tracker blink event — widened to the tracker saccade event that contains
  it, because EyeLink reports every blink inside a (spurious) saccade of the closing and opening lid
  (SR Research, EyeLink 1000 User Manual, "Blinks");
* ``margin``: it lies within ``margin_ms`` of an excluded sample or of a gap (a time step above
  ``gap_factor`` sample intervals, e.g. between recording blocks);
* ``short``: its segment is shorter than ``min_segment_ms`` (or than the differentiation window).

Everything else belongs to a segment (a run of consecutive valid samples with no gap), processed on
its own. Defaults: ``margin_ms`` = 50 ms — the lid's partial occlusion before and after a blink and
the tracker's recovery distort gaze for tens of ms beyond the event (pupil-size studies pad blinks by
50–150 ms, e.g. Mathôt et al., Behav. Res. Methods 50:94, 2018, who use the velocity profile to find
the edges); our figure ``velocity_filter.png`` shows the remaining edges. ``gap_factor`` = 1.5 (a
missing sample at 1 kHz is a 2 ms step).
"""

from __future__ import annotations

import numpy as np

from .._limits import GAZE_LIMIT_DEG

__all__ = ["REASONS", "find_segments"]

#: Exclusion codes, in the order they are decided; ``ok`` = in a segment.
REASONS = ("ok", "missing", "beyond_limit", "blink", "margin", "short")


def _mark_intervals(t: np.ndarray, intervals: np.ndarray, mask: np.ndarray) -> None:
    for s, e in np.asarray(intervals, dtype=float).reshape(-1, 2):
        i0, i1 = np.searchsorted(t, s, "left"), np.searchsorted(t, e, "right")
        mask[i0:i1] = True


def find_segments(
    t: np.ndarray,
    h_deg: np.ndarray,
    v_deg: np.ndarray,
    *,
    sample_rate_hz: float,
    blinks: np.ndarray,
    saccades: np.ndarray,
    margin_ms: float = 50.0,
    gap_factor: float = 1.5,
    min_segment_ms: float = 50.0,
    min_samples: int = 3,
) -> tuple[np.ndarray, np.ndarray, list[tuple[int, int]]]:
    """(segment id (N,) int, −1 outside segments; reason code index (N,) into :data:`REASONS`; list of
    [start, stop) sample index pairs). Times ``t`` s; angles degrees."""
    t = np.asarray(t, dtype=float)
    N = t.size
    reason = np.zeros(N, dtype=np.int8)
    missing = ~(np.isfinite(h_deg) & np.isfinite(v_deg))
    reason[missing] = 1
    beyond = ~missing & ((np.abs(np.nan_to_num(h_deg)) > GAZE_LIMIT_DEG) | (np.abs(np.nan_to_num(v_deg)) > GAZE_LIMIT_DEG))
    reason[beyond] = 2
    blink = np.zeros(N, dtype=bool)
    bl = np.asarray(blinks, dtype=float).reshape(-1, 2)
    sc = np.asarray(saccades, dtype=float).reshape(-1, 2)
    widened = []
    for s, e in bl:
        inside = sc[(sc[:, 0] <= s) & (sc[:, 1] >= e)]
        widened.append((min(s, inside[:, 0].min()), max(e, inside[:, 1].max())) if inside.size else (s, e))
    _mark_intervals(t, np.array(widened).reshape(-1, 2), blink)
    reason[(reason == 0) & blink] = 3
    bad = reason != 0
    dt_nom = 1.0 / sample_rate_hz
    gap_after = np.zeros(N, dtype=bool)
    gap_after[:-1] = np.diff(t) > gap_factor * dt_nom
    # Margin: samples within margin_ms of an excluded sample or a gap edge.
    margin = np.zeros(N, dtype=bool)
    m_s = margin_ms / 1000.0
    if m_s > 0:
        edges = np.concatenate([t[bad], t[:-1][gap_after[:-1]], t[1:][gap_after[:-1]]])
        if edges.size:
            edges.sort()
            k = np.searchsorted(edges, t)
            d_next = np.abs(edges[np.minimum(k, edges.size - 1)] - t)
            d_prev = np.abs(t - edges[np.maximum(k - 1, 0)])
            margin = (np.minimum(d_next, d_prev) <= m_s + 1e-12) & ~bad
    reason[margin] = 4
    ok = reason == 0
    seg = np.full(N, -1, dtype=np.int64)
    segments: list[tuple[int, int]] = []
    # Runs of ok samples, also split at gaps.
    brk = np.flatnonzero(np.diff(ok.astype(np.int8)) != 0) + 1
    starts = np.concatenate([[0], brk])
    stops = np.concatenate([brk, [N]])
    for s0, s1 in zip(starts, stops):
        if not ok[s0]:
            continue
        cuts = [s0] + [int(i) + 1 for i in np.flatnonzero(gap_after[s0:s1 - 1]) + s0] + [s1]
        for a, b in zip(cuts[:-1], cuts[1:]):
            if (b - a) < max(min_samples, 2) or (t[b - 1] - t[a]) * 1000.0 < min_segment_ms:
                reason[a:b] = 5
                continue
            seg[a:b] = len(segments)
            segments.append((a, b))
    return seg, reason, segments
