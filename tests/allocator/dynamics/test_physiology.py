"""Hill-type physiology (Thelen 2003 curves) and the physiology switch of the allocation."""

import numpy as np
import pytest

from allocator import EyeModel, OptionError, allocate
from allocator.geometry import gaze_rotations, listing_rotation_matrices
from allocator._errors import ModelError
from allocator.dynamics import (
    HillParameters,
    active_force_length,
    allocate_with_physiology,
    muscle_state,
    passive_force_length,
)
from allocator.dynamics.physiology import parse_physiology, rest_lengths


def test_passive_force_is_zero_up_to_rest_length_and_grows_with_stretch():
    l_short = np.linspace(0.5, 1.0, 11)
    assert np.all(passive_force_length(l_short) == 0.0)
    l_long = np.linspace(1.0, 1.6, 61)
    f = passive_force_length(l_long)
    assert f[0] == 0.0
    assert np.all(np.diff(f) > 0)
    # Thelen 2003: the passive force equals the maximum isometric force at 1 + ε₀ strain.
    assert passive_force_length(1.6, 5.0, 0.6) == pytest.approx(1.0, rel=1e-12)
    assert passive_force_length(1.5, 5.0, 0.5) == pytest.approx(1.0, rel=1e-12)


def test_active_curve_peaks_at_optimal_length():
    x = np.linspace(0.4, 1.6, 1201)
    f = active_force_length(x)
    assert x[np.argmax(f)] == pytest.approx(1.0)
    assert f.max() == pytest.approx(1.0)
    assert np.all(np.diff(f[x < 1.0]) > 0) and np.all(np.diff(f[x > 1.0]) < 0)
    # γ = 0.45: at 30 % off optimum the multiplier is exp(-0.09/0.45).
    assert active_force_length(1.3) == pytest.approx(np.exp(-0.2))


def test_state_at_primary_position_is_rest(model):
    st = muscle_state(model, np.eye(3)[None])
    assert np.allclose(st.length_change, 0.0, atol=1e-12)
    assert np.all(st.passive_tension == 0.0)
    assert np.allclose(st.passive_torque, 0.0)
    # Active bound peaks at rest: F_max / λ, i.e. the LR's 1.471 N for every muscle of the default model.
    assert np.allclose(st.upper[0], model.max_force / model.lam)
    assert np.allclose(st.musculotendon_length[0], model.optimal_fiber_length + model.tendon_slack_length)


def test_passive_tension_grows_with_gaze_and_restores(model):
    h = np.array([0.0, 10.0, 20.0, 30.0])
    st = muscle_state(model, listing_rotation_matrices(h, np.zeros_like(h)))
    lr, mr = model.index("LR"), model.index("MR")
    # Adduction (+h) stretches the LR and shortens the MR.
    assert np.all(np.diff(st.length_change[:, lr]) > 0)
    assert np.all(np.diff(st.passive_tension[:, lr]) > 0)
    assert np.all(st.passive_tension[1:, mr] == 0.0)
    # The LR's active bound falls as it leaves its optimal length.
    assert np.all(np.diff(st.upper[:, lr]) < 0)
    # The passive torque opposes the rotation (abducting, −z, for an adducted right eye).
    assert np.all(st.passive_torque[1:, 2] < 0)


def test_passive_torque_is_moment_of_passive_tensions(model):
    R = listing_rotation_matrices(np.array([-25.0]), np.array([15.0]))
    st = muscle_state(model, R)
    paths = model.paths_at(R)
    direct = np.einsum("nk,n->k", paths.moment[0], st.passive_tension[0])
    assert np.allclose(st.passive_torque[0], direct, atol=1e-14)


def test_rest_length_from_model_file_overrides_primary(model):
    d = model.to_dict()
    for m in d["muscles"]:
        m["rest_length_mm"] = 30.0
    m2 = EyeModel.from_dict(d)
    assert np.allclose(rest_lengths(m2), 30.0)
    st = muscle_state(m2, np.eye(3)[None])
    assert np.allclose(st.length_change[0], model.path_lengths() - 30.0)


def test_physiology_off_is_the_core_allocation(model):
    gaze = {"horizontal_deg": 15.0, "vertical_deg": -10.0}
    r = allocate_with_physiology([0.2, 0.1, 0.5], gaze=gaze, physiology=False)
    core = allocate([0.2, 0.1, 0.5], gaze=gaze)
    assert np.allclose(r.allocation.forces, core.forces)
    assert np.all(r.passive_tensions == 0.0)
    assert np.all(np.isnan(r.fiber_length_norm))


def test_physiology_on_balances_net_torque_with_passive_part(model):
    gaze = {"horizontal_deg": 30.0, "vertical_deg": 0.0}
    T = np.array([0.0, 0.0, 1.0])
    r = allocate_with_physiology(T, gaze=gaze, physiology=True)
    assert r.status == "optimal"
    G = model.moment_matrix(gaze)
    net = G @ r.allocation.forces + G @ (r.passive_tensions / model.lam)
    assert np.allclose(net, T, atol=1e-9)
    assert np.allclose(r.active_torque, T - r.passive_torque)
    assert np.all(r.allocation.forces <= r.upper + 1e-12)
    st = muscle_state(model, gaze_rotations(gaze)[0])
    assert np.allclose(r.upper, st.upper[0])


def test_user_upper_is_combined_by_minimum(model):
    r = allocate_with_physiology([0.0, 0.0, 0.3], gaze={"horizontal_deg": 20.0, "vertical_deg": 0.0},
                                 upper={"MR": 0.1})
    assert r.upper[model.index("MR")] == pytest.approx(0.1)
    assert r.upper[model.index("LR")] < 1.471


def test_only_active_or_only_passive(model):
    gaze = {"horizontal_deg": 25.0, "vertical_deg": 0.0}
    a = allocate_with_physiology([0, 0, 0.5], gaze=gaze, physiology={"passive": False})
    assert np.all(a.passive_tensions == 0) and np.all(a.upper < 1.471 + 1e-12)
    p = allocate_with_physiology([0, 0, 0.5], gaze=gaze, physiology={"active": False})
    assert p.passive_tensions.max() > 0 and np.allclose(p.upper, 1.471)


def test_physiology_option_errors_name_the_field():
    with pytest.raises(OptionError) as e:
        parse_physiology({"gamma": 0.4})
    assert e.value.field == "physiology.gamma" and "active_width" in e.value.choices
    with pytest.raises(OptionError) as e:
        parse_physiology({"passive_strain": -1})
    assert e.value.field == "physiology.passive_strain"
    with pytest.raises(OptionError) as e:
        parse_physiology({"family": "hill1938"})
    assert e.value.choices == ("thelen2003",)
    with pytest.raises(OptionError):
        parse_physiology(3)
    assert parse_physiology(True) == HillParameters()
    assert parse_physiology(False) is None


def test_model_without_fibre_lengths_is_a_model_error(model):
    d = model.to_dict()
    for m in d["muscles"]:
        m.pop("optimal_fiber_length_mm")
    bare = EyeModel.from_dict(d)
    with pytest.raises(ModelError) as e:
        allocate_with_physiology([0, 0, 0.1], model=bare)
    assert "optimal_fiber_length_mm" in e.value.field
    # Without physiology the same model allocates fine.
    assert allocate_with_physiology([0, 0, 0.1], model=bare, physiology=False).status == "optimal"
