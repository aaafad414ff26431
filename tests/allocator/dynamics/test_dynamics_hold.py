"""Gaze holding against passive tissue and passive muscle forces; tissue model."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from allocator import OptionError
from allocator.geometry import gaze_rotations
from allocator.dynamics import TissueParameters, hold
from allocator.dynamics.tissue import parse_tissue


def test_primary_position_needs_no_force():
    r = hold(None)
    assert r.status == "optimal"
    assert np.allclose(r.torque, 0.0) and np.allclose(r.tensions, 0.0)


@pytest.mark.parametrize("gaze", [(20.0, 0.0), (-30.0, 10.0), (10.0, -25.0)])
def test_hold_balances_tissue_and_passive_muscles(model, gaze):
    g = {"horizontal_deg": gaze[0], "vertical_deg": gaze[1]}
    r = hold(g)
    assert r.status == "optimal"
    R = gaze_rotations(g)[0][0]
    phi = Rotation.from_matrix(R).as_rotvec()
    assert np.allclose(r.torque, 2.225 * phi)  # UPAT stiffness, N·mm/rad
    assert np.allclose(r.tissue_torque, -r.torque)
    G = model.moment_matrix(g)
    total = G @ r.allocation.forces + G @ (r.passive_tensions / model.lam) + r.tissue_torque
    assert np.allclose(total, 0.0, atol=1e-9)
    assert np.all(r.tensions >= -1e-12)


def test_switches_change_the_load():
    g = {"horizontal_deg": 25.0, "vertical_deg": 0.0}
    none = hold(g, physiology=False, tissue=False)
    assert np.allclose(none.torque, 0) and np.allclose(none.tensions, 0)
    only_muscle = hold(g, tissue=False)
    assert np.allclose(only_muscle.torque, 0)
    assert only_muscle.passive_tensions.max() > 0
    stiff = hold(g, physiology=False, tissue={"elastic_n_mm_per_rad": 4.45})
    soft = hold(g, physiology=False)
    assert np.allclose(stiff.allocation.forces, 2 * soft.allocation.forces)
    collins = hold(g, physiology=False, tissue="collins1981")
    assert collins.torque[2] == pytest.approx(9.80665e-3 * 11.99 * np.radians(25.0) * 180 / np.pi, rel=1e-9)


def test_holding_is_mirror_symmetric_between_eyes():
    g = {"horizontal_deg": 20.0, "vertical_deg": 10.0}
    right, left = hold(g, eye="right"), hold(g, eye="left")
    assert np.allclose(right.tensions, left.tensions, atol=1e-12)
    assert np.allclose(right.torque * [1, -1, -1], left.torque)


def test_tensions_are_in_the_published_range():
    # Collins et al. 1975: horizontal recti hold ~8-12 g about 15° outside their field of action and up to
    # ~40 g at extreme gaze. Our LR holding 30° abduction should be the same order (1-60 gf).
    r = hold({"horizontal_deg": -30.0, "vertical_deg": 0.0})
    lr_gf = r.tensions[r.muscles.index("LR")] / 9.80665e-3
    assert 1.0 < lr_gf < 60.0


def test_pseudo_inverse_negative_tension_is_reported_not_clipped():
    r = hold({"horizontal_deg": 20.0, "vertical_deg": 0.0}, strategy="pseudo_inverse", physiology=False)
    assert r.status == "negative_tension"
    assert r.allocation.forces.min() < 0


def test_tissue_option_errors():
    with pytest.raises(OptionError) as e:
        parse_tissue("jelly", 12.0)
    assert e.value.choices == ("upat", "collins1981")
    with pytest.raises(OptionError) as e:
        parse_tissue({"stiffness": 1}, 12.0)
    assert e.value.field == "tissue.stiffness"
    with pytest.raises(OptionError) as e:
        parse_tissue({"viscous_n_mm_s_per_rad": -2}, 12.0)
    assert e.value.field == "tissue.viscous_n_mm_s_per_rad"
    assert parse_tissue(True, 12.0) == TissueParameters.upat()
    assert parse_tissue(False, 12.0) is None
