"""Seeded test sequences: saccade-like (a fast gaze shift with a pulse-step torque) and pursuit-like
(sinusoidal gaze and torque) at 1 kHz, in the head frame (N·mm, Fick degrees)."""

from __future__ import annotations

import numpy as np


def saccade(seed: int, N: int = 120, dt: float = 1e-3, amplitude_deg: float = 15.0):
    """(torques (N, 3) N·mm, gazes (N, 2) deg, times (N,) s): a minimum-jerk horizontal/vertical gaze
    shift in the first 40 % of the samples, with a pulse (acceleration) then step (hold) torque."""
    rng = np.random.default_rng(seed)
    t = np.arange(N) * dt
    s = np.clip(t / (0.4 * N * dt), 0.0, 1.0)
    mj = 10 * s**3 - 15 * s**4 + 6 * s**5
    direction = rng.normal(size=2)
    direction /= np.linalg.norm(direction)
    start = rng.uniform(-5, 5, size=2)
    gazes = start + amplitude_deg * mj[:, None] * direction[None, :]
    pulse = np.where(s < 1.0, np.sin(np.pi * s), 0.0)
    axis = np.array([direction[1], rng.uniform(-0.2, 0.2), direction[0]])
    step = rng.uniform(1.0, 3.0) * axis
    torques = 12.0 * pulse[:, None] * axis[None, :] + (mj[:, None] * step[None, :]) + rng.normal(scale=0.05, size=(N, 3))
    return torques, gazes, t


def pursuit(seed: int, N: int = 120, dt: float = 1e-3, amplitude_deg: float = 10.0, torque_Nmm: float = 4.0):
    """(torques, gazes, times): smooth pursuit of a target moving on an ellipse, torques sinusoidal."""
    rng = np.random.default_rng(seed)
    t = np.arange(N) * dt
    f = rng.uniform(2.0, 6.0)
    ph = rng.uniform(0, 2 * np.pi, size=3)
    gazes = np.stack([amplitude_deg * np.sin(2 * np.pi * f * t + ph[0]),
                      0.5 * amplitude_deg * np.cos(2 * np.pi * f * t + ph[1])], axis=1)
    amp = torque_Nmm * rng.uniform(0.3, 1.0, size=3)
    torques = amp[None, :] * np.sin(2 * np.pi * f * t[:, None] + ph[None, :])
    return torques, gazes, t
