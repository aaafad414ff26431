"""Orientation, angular velocity ω and acceleration α of the globe from Fick gaze angles, per segment.

1. The angles h (adduction) and v (elevation) of one segment are smoothed and differentiated by a
   zero-phase filter:

   * ``savgol`` (default): Savitzky–Golay, polynomial order ``order`` = 2 over ``window_ms`` = 10 ms
     (the smallest odd number of samples spanning it), giving h, ḣ, ḧ from one local fit. The filter
     is Nyström & Holmqvist's (Behav. Res. Methods 42:188–204, 2010), who use 20 ms; on the real
     EyeLink recordings (eyelinkio's two 1000 Hz test files, saccades ≥ 3°) 20 ms lowers peak
     velocity to a median 0.88–0.90 of the tracker's own, 10 ms keeps 0.955–0.97 (5 ms: 1.02–1.05
     but still-eye noise 2.7–3.7 deg/s against 1.9–2.1 at 10 ms): docs/recording-filter.png, made by
     ``benchmarks/bench_recording.py --figure``;
   * ``butterworth``: a low-pass Butterworth of order ``order`` at ``cutoff_hz`` run forwards and
     backwards (``scipy.signal.filtfilt``, zero phase), then central differences.

2. The orientation follows Listing's law (:func:`allocator.geometry.listing_rotation_matrices`,
   mirrored for a left eye): R(h, v). ω and α follow from the chain rule, not from differentiating
   the angles as if they were a rotation vector (Listing's half-angle rule makes ω leave Listing's
   plane when gaze is eccentric):

       Ṙ = R_h ḣ + R_v v̇,   [ω]× = Ṙ Rᵀ,
       R̈ = R_hh ḣ² + 2 R_hv ḣ v̇ + R_vv v̇² + R_h ḧ + R_v v̈,   [α]× = skew(R̈ Rᵀ)

   (head frame, rad/s and rad/s²; [α]× = d/dt(Ṙ Rᵀ) = R̈ Rᵀ + Ṙ Ṙᵀ whose second term is symmetric).
   The partial derivatives of R are central differences (steps 1e-4 rad and 1e-3 rad for the second
   ones: relative errors below 1e-7). A constant-velocity rotation about a fixed axis gives α = 0 to
   round-off.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .._errors import OptionError
from ..geometry import listing_rotation_matrices

__all__ = ["FilterOptions", "FILTERS", "differentiate", "orientation_kinematics", "window_samples"]

#: Differentiation filters.
FILTERS = ("savgol", "butterworth")


@dataclass(frozen=True)
class FilterOptions:
    """``method`` (savgol | butterworth); ``window_ms`` (savgol, ms); ``order`` (savgol polynomial order,
    ≥ 2 for α; butterworth filter order); ``cutoff_hz`` (butterworth, Hz)."""

    method: str = "savgol"
    window_ms: float = 10.0
    order: int = 2
    cutoff_hz: float = 75.0

    def __post_init__(self) -> None:
        if self.method not in FILTERS:
            raise OptionError("filter.method", f"unknown filter {self.method!r}", choices=FILTERS)
        if not (np.isfinite(self.window_ms) and self.window_ms > 0):
            raise OptionError("filter.window_ms", f"must be > 0 ms, got {self.window_ms!r}")
        if not isinstance(self.order, int) or isinstance(self.order, bool) or not 1 <= self.order <= 8:
            raise OptionError("filter.order", f"must be an integer in 1..8, got {self.order!r}")
        if self.method == "savgol" and self.order < 2:
            raise OptionError("filter.order", "a Savitzky–Golay acceleration needs polynomial order ≥ 2")
        if not (np.isfinite(self.cutoff_hz) and self.cutoff_hz > 0):
            raise OptionError("filter.cutoff_hz", f"must be > 0 Hz, got {self.cutoff_hz!r}")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["source"] = ("Savitzky–Golay order 2 (Nyström & Holmqvist, Behav. Res. Methods 42:188, 2010); 10 ms keeps "
                       "peak saccade velocity on real EyeLink recordings (docs/recording.md)"
                       if self.method == "savgol" else "Butterworth low-pass, filtfilt (zero phase)")
        return d


def window_samples(opts: FilterOptions, rate_hz: float) -> int:
    """The Savitzky–Golay window in samples: the smallest odd count spanning ``window_ms``, at least
    ``order + 2`` (Butterworth: the 3·(order+1) samples filtfilt pads with)."""
    if opts.method == "butterworth":
        return 3 * (opts.order + 1) + 1
    n = int(np.ceil(opts.window_ms * rate_hz / 1000.0))
    n += 1 - n % 2
    return max(n, opts.order + 2 + (opts.order % 2 == 1))


def differentiate(x: np.ndarray, dt: float, opts: FilterOptions, rate_hz: float) -> tuple[np.ndarray, ...]:
    """(x, ẋ, ẍ) of one segment's samples (uniform step ``dt`` s), smoothed by the zero-phase filter."""
    from scipy.signal import butter, filtfilt, savgol_filter

    x = np.asarray(x, dtype=float)
    if opts.method == "savgol":
        w = window_samples(opts, rate_hz)
        if x.size < w:
            raise OptionError("filter.window_ms", f"a segment of {x.size} samples is shorter than the window ({w})")
        return tuple(savgol_filter(x, w, opts.order, deriv=d, delta=dt, mode="interp") for d in (0, 1, 2))
    nyq = rate_hz / 2.0
    if opts.cutoff_hz >= nyq:
        raise OptionError("filter.cutoff_hz", f"must be below the Nyquist frequency {nyq:g} Hz")
    b, a = butter(opts.order, opts.cutoff_hz / nyq)
    xs = filtfilt(b, a, x)
    v = np.gradient(xs, dt)
    return xs, v, np.gradient(v, dt)


def _rot(h: np.ndarray, v: np.ndarray, left: bool) -> np.ndarray:
    R = listing_rotation_matrices(np.degrees(h), np.degrees(v))
    if left:  # M R M with M = diag(−1, 1, 1): the entries (0, 1), (0, 2), (1, 0), (2, 0) change sign
        R[:, 0, 1:] *= -1.0
        R[:, 1:, 0] *= -1.0
    return R


def _vee(S: np.ndarray) -> np.ndarray:
    A = 0.5 * (S - np.swapaxes(S, -1, -2))
    return np.stack([A[..., 2, 1], A[..., 0, 2], A[..., 1, 0]], axis=-1)


def orientation_kinematics(h: np.ndarray, hd: np.ndarray, hdd: np.ndarray, v: np.ndarray, vd: np.ndarray,
                           vdd: np.ndarray, eye: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(R (N, 3, 3), ω (N, 3) rad/s, α (N, 3) rad/s²) in the head frame from Fick angles (rad) and their
    time derivatives (rad/s, rad/s²) under Listing's law (module docstring)."""
    left = eye == "left"
    R = _rot(h, v, left)
    e1, e2 = 1e-4, 1e-3
    Rh = (_rot(h + e1, v, left) - _rot(h - e1, v, left)) / (2 * e1)
    Rv = (_rot(h, v + e1, left) - _rot(h, v - e1, left)) / (2 * e1)
    R0 = _rot(h, v, left)
    Rhh = (_rot(h + e2, v, left) - 2 * R0 + _rot(h - e2, v, left)) / (e2 * e2)
    Rvv = (_rot(h, v + e2, left) - 2 * R0 + _rot(h, v - e2, left)) / (e2 * e2)
    Rhv = (_rot(h + e2, v + e2, left) - _rot(h + e2, v - e2, left) - _rot(h - e2, v + e2, left)
           + _rot(h - e2, v - e2, left)) / (4 * e2 * e2)
    a, b = hd[:, None, None], vd[:, None, None]
    Rd = Rh * a + Rv * b
    Rdd = Rhh * a * a + 2 * Rhv * a * b + Rvv * b * b + Rh * hdd[:, None, None] + Rv * vdd[:, None, None]
    Rt = np.swapaxes(R, 1, 2)
    return R, _vee(Rd @ Rt), _vee(Rdd @ Rt)
