"""Gaze profiles: shape-preserving (PCHIP) interpolation starts and ends at rest, holds held segments,
does not overshoot, keeps Listing's law; ω is the true angular velocity of the planned path."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from allocator import OptionError, gaze_profile, simulate
from allocator.geometry import listing_rotation_matrices

T = [0.0, 0.05, 0.1, 0.2]
G = [[0.0, 0.0], [5.0, 2.0], [10.0, 4.0], [10.0, 4.0]]  # the profile (t_s, h°, v°)


def fick(R: np.ndarray) -> np.ndarray:
    """Fick angles (N, 2) degrees of the line of sight d = R ŷ: h = atan2(−d_x, d_y), v = asin d_z."""
    d = R[:, :, 1]
    return np.degrees(np.stack([np.arctan2(-d[:, 0], d[:, 1]), np.arcsin(np.clip(d[:, 2], -1, 1))], axis=1))


def test_pchip_starts_and_ends_at_rest_and_holds_the_held_segment():
    tr = gaze_profile(T, G, dt_s=1e-3)
    assert np.array_equal(tr.omega0, np.zeros(3))
    # Velocity at every step boundary: ω₀ + Σ α Δt.
    omega = tr.omega0 + np.vstack([np.zeros(3), np.cumsum(tr.acceleration * tr.dt[:, None], axis=0)])
    assert np.abs(omega[-1]).max() < 1e-12
    held = tr.times >= 0.1 - 1e-12
    np.testing.assert_allclose(tr.planned[held], tr.planned[held][:1].repeat(held.sum(), 0), atol=1e-15)
    assert np.abs(omega[held]).max() < 1e-12
    assert np.abs(tr.acceleration[held[:-1]]).max() < 1e-9


def test_pchip_does_not_overshoot_and_keeps_listing():
    tr = gaze_profile(T, G, dt_s=1e-3)
    f = fick(tr.planned)
    assert f[:, 0].max() <= 10.0 + 1e-9 and f[:, 1].max() <= 4.0 + 1e-9
    assert f[:, 0].min() >= -1e-9 and f[:, 1].min() >= -1e-9
    assert np.all(np.diff(f[:, 0]) >= -1e-9) and np.all(np.diff(f[:, 1]) >= -1e-9)  # monotone keys: monotone path
    # Listing's law along the path: the rotation vector has no y (torsional) component.
    assert np.abs(Rotation.from_matrix(tr.planned).as_rotvec()[:, 1]).max() < 1e-12
    # Through the keys exactly.
    for tk, g in zip(T, G):
        k = int(round(tk / 1e-3))
        np.testing.assert_allclose(tr.planned[k], listing_rotation_matrices(np.array([g[0]]), np.array([g[1]]))[0],
                                   atol=1e-12)


def test_spline_option_is_the_old_behaviour_and_does_overshoot():
    tr = gaze_profile(T, G, dt_s=1e-3, interpolation="spline")
    assert fick(tr.planned)[:, 0].max() > 10.5  # the overshoot the issue reported (10.9°)
    assert np.abs(tr.omega0).max() > 0.1  # starts moving
    with pytest.raises(OptionError, match="valid choices: pchip, spline"):
        gaze_profile(T, G, interpolation="linear")


def test_omega_is_the_derivative_of_the_planned_orientation():
    tr = gaze_profile([0.0, 0.04, 0.09], [[0.0, 0.0], [20.0, -15.0], [-10.0, 30.0]], dt_s=1e-4)
    omega = tr.omega0 + np.vstack([np.zeros(3), np.cumsum(tr.acceleration * tr.dt[:, None], axis=0)])
    R = tr.planned
    # Central difference of R: ω× ≈ (R_{k+1} − R_{k−1}) R_kᵀ / 2Δt.
    W = np.einsum("nij,nkj->nik", R[2:] - R[:-2], R[1:-1]) / (2e-4)
    w_fd = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=1)
    assert np.abs(w_fd - omega[1:-1]).max() < 1e-3 * np.abs(omega).max()


def test_simulated_eye_tracks_the_profile_and_ends_still():
    r = simulate(gaze_profile(T, G, dt_s=1e-3))
    assert r.tracking_error_deg.max() < 0.01
    end = fick(r.rotation[-1:])[0]
    np.testing.assert_allclose(end, [10.0, 4.0], atol=0.01)
