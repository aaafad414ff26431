"""Tonic activation floor: off by default (tensions exactly 0 in primary position, as before); on, every
muscle pulls at least a_t · F_max · f_L and the torque balance still holds (KKT of the bounded QP)."""

from __future__ import annotations

import numpy as np
import pytest

import allocator
from allocator import OptionError, hold
from allocator.model import resolve_model
from allocator.dynamics.physiology import TONIC_ACTIVATION_COLLINS_1975, HillParameters, parse_physiology

PRIMARY = {"horizontal_deg": 0.0, "vertical_deg": 0.0}


def test_default_is_off_and_primary_position_is_slack():
    assert HillParameters().tonic_activation == 0.0
    assert np.all(hold(PRIMARY).tensions == 0.0)


def test_collins_value_is_eight_grams_over_the_mr_maximum():
    assert TONIC_ACTIVATION_COLLINS_1975 == pytest.approx(8 * 9.80665e-3 / 1.574, abs=1e-3)
    p = parse_physiology({"tonic_activation": "collins1975"})
    assert p.tonic_activation == TONIC_ACTIVATION_COLLINS_1975 and "Collins" in p.to_dict()["tonic_source"]


@pytest.mark.parametrize("gaze", [PRIMARY, {"horizontal_deg": 20.0, "vertical_deg": 10.0},
                                  {"horizontal_deg": -30.0, "vertical_deg": -15.0}])
def test_floor_holds_every_muscle_and_keeps_the_balance(gaze):
    r = hold(gaze, physiology={"tonic_activation": 0.05})
    a = r.allocation
    floor = 0.05 * np.asarray(resolve_model(None, None).max_force) * r.active_multiplier
    assert r.status == "optimal"
    assert np.all(a.tensions >= floor - 1e-9) and np.all(a.tensions > 0)
    assert np.linalg.norm(r.residual) < 1e-9
    # KKT of min Σ F² s.t. G F = T, F ≥ ℓ: F = ℓ + μ with Gᵀν stationarity: F − Gᵀν ≥ 0 only where F = ℓ.
    G = resolve_model(None, None).moment_matrix(gaze)
    lower = floor / np.asarray(resolve_model(None, None).lam)
    F = np.asarray(a.forces)
    nu, *_ = np.linalg.lstsq(G.T[F > lower + 1e-7], F[F > lower + 1e-7], rcond=None)
    mult = F - G.T @ nu  # multipliers of the active lower bounds: ≥ 0, zero on free muscles
    assert np.all(mult[F <= lower + 1e-7] >= -1e-7) and np.allclose(mult[F > lower + 1e-7], 0, atol=1e-7)


def test_floor_needs_a_strategy_with_lower_bounds():
    with pytest.raises(OptionError, match="nonnegative_qp"):
        allocator.allocate_with_physiology([0, 0, 0], strategy="pseudo_inverse", physiology={"tonic_activation": 0.05})
    for bad in (1.0, -0.1, "lots", True):
        with pytest.raises(OptionError, match="tonic_activation"):
            parse_physiology({"tonic_activation": bad})
