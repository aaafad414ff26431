"""Shared one-row maths of the strategies' fast paths (:meth:`._base.Strategy.fast_path`).

One request at one gaze: G (3, n) mm (λ-scaled) is given as three component lists ``gx``, ``gy``,
``gz`` of plain floats, the torque T (3,) N·mm as a tuple. For one request every numpy call costs
about a micro-second of fixed overhead, so these helpers use scalar arithmetic on the n ≈ 6 muscles,
and the bounded QP is the engine's own compiled row kernel (:func:`._qp_kernel.newton_one`: the dual
semi-smooth Newton iteration the batched engine runs on every row, called for one row).

What is specific to one strategy (the pseudo-inverse's Gram inverse, min_activation's support
enumeration) lives in that strategy's module; what several share lives here.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


__all__ = ["FastRequest", "kernel_row", "qp_row", "dot3", "cross3", "EPS"]

EPS = float(np.finfo(float).eps)

_KERNEL: tuple | None = None


def _bind_kernel() -> tuple:
    """(``newton_one``, ``CONVERGED``, ``OUTSIDE``) of :mod:`._qp_kernel`, imported on first use rather
    than with the package (they bring numba: 0.2 s of ``import allocator``), bound once because an
    import statement per call would cost micro-seconds on the one-request path."""
    global _KERNEL
    from . import _qp_kernel

    _KERNEL = (_qp_kernel.newton_one, _qp_kernel.CONVERGED, _qp_kernel.OUTSIDE)
    return _KERNEL


class FastRequest:
    """One request as a fast path sees it: G (3, n) as component lists ``gx``, ``gy``, ``gz`` (mm),
    ``torque`` (3,) N·mm, ``muscles`` the model's names (in G's column order)."""

    __slots__ = ("gx", "gy", "gz", "torque", "muscles")

    def __init__(self, gx: list[float], gy: list[float], gz: list[float], torque: tuple[float, float, float],
                 muscles: tuple[str, ...]):
        self.gx, self.gy, self.gz, self.torque, self.muscles = gx, gy, gz, torque, muscles

    @property
    def columns(self) -> list[tuple[float, float, float]]:
        """G's columns gᵢ (mm), one per muscle."""
        return list(zip(self.gx, self.gy, self.gz))


def kernel_row(req: FastRequest, scalars: dict[str, Any], lower: np.ndarray, upper: np.ndarray, target: float,
               accept: float) -> tuple[list[float], float] | bool | None:
    """The engine's compiled row kernel for one row of the bounded QP (weights ``scalars``'s).
    Returns (F list N, ‖GF − T‖ N·mm) when the residual is ≤ ``target``; False when T is proven
    farther than ``accept`` (N·mm) from the attainable set; None when the row needs the batched
    engine (a singular start, the iteration limit). ``lower``, ``upper`` (n,) N read-only float64."""
    G = np.array((req.gx, req.gy, req.gz))[:, :, None]  # (3, n, 1), the kernels' component-major layout
    G.flags.writeable = False  # the kernel's one compiled signature takes read-only inputs
    newton_one, CONVERGED, OUTSIDE = _KERNEL or _bind_kernel()
    F, rn, code = newton_one(G, req.torque, scalars["_w_array"], lower, upper, target, accept)
    if code == CONVERGED:
        return F.tolist(), rn
    return False if code == OUTSIDE else None


def qp_target(req: FastRequest, scalars: dict[str, Any], tol: float) -> float:
    """The batched engine's residual target for a row (N·mm): tol·‖T‖, plus the round-off of the
    lower bounds' torque Σ|lᵢ|‖gᵢ‖ when any lower bound is nonzero."""
    T = req.torque
    target = tol * math.sqrt(T[0] ** 2 + T[1] ** 2 + T[2] ** 2)
    if scalars["_any_l"]:
        gx, gy, gz, lo = req.gx, req.gy, req.gz, scalars["_l"]
        target += 100 * EPS * sum(abs(lo[k]) * math.sqrt(gx[k] ** 2 + gy[k] ** 2 + gz[k] ** 2) for k in range(len(gx)))
    return target


def qp_row(req: FastRequest, scalars: dict[str, Any], tol: float) -> tuple[list[float], float] | None:
    """The lexicographic bounded QP (``nonnegative_qp``'s problem) for one attainable row:
    (F N, certificate ‖r‖/(1 + ‖T‖) N·mm) or None (unattainable or hard: the batched engine)."""
    T = req.torque
    scale = 1.0 + math.sqrt(T[0] ** 2 + T[1] ** 2 + T[2] ** 2)
    # Accepted: the batched engine's torque tolerance, tol·‖T‖ plus the rounding of G l
    # (allocator._certify.torque_tolerance; scale-aware, not tol·(1 + ‖T‖)).
    target = qp_target(req, scalars, tol)
    out = kernel_row(req, scalars, scalars["_l_array"], scalars["_u_array"], target, target)
    if not out:
        return None
    F, rn = out
    return F, rn / scale


def dot3(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross3(a, b) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
