"""Rigid-body dynamics of the globe, trajectories and the simulator."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from allocator import OptionError
from allocator.dynamics import (
    acceleration_profile,
    gaze_profile,
    motion_axis,
    primitive_motion,
    simulate,
)
from allocator.dynamics.integrator import step
from allocator.dynamics.units import (
    angular_acceleration_rad_s2,
    inertial_torque_n_mm,
    mg_mm2_s2_to_n_mm,
    n_mm_to_mg_mm2_s2,
)


def test_unit_conversions_are_derived_not_guessed(model):
    # 4.8e4 mg·mm²/s² = 4.8e4 · 1e-6 kg · mm²/s² = 0.048 kg·mm²/s²; 1 kg·mm²/s² = 1e-3 N·mm.
    assert mg_mm2_s2_to_n_mm(4.8e4) == pytest.approx(4.8e-5)
    assert n_mm_to_mg_mm2_s2(4.8e-5) == pytest.approx(4.8e4)
    I = model.inertia_kg_mm2
    assert I == pytest.approx(0.4 * 7.5e-3 * 11.99**2)
    # SI cross-check: T [N·m] = I [kg·m²] α.
    alpha = np.array([0.0, 0.0, 12.5])
    t_si = (I * 1e-6) * alpha
    assert np.allclose(inertial_torque_n_mm(I, alpha), t_si * 1e3)
    assert np.allclose(angular_acceleration_rad_s2(I, inertial_torque_n_mm(I, alpha)), alpha)


def test_zero_torque_keeps_angular_velocity_constant(model):
    w0 = np.array([0.3, -1.2, 2.0])
    traj = acceleration_profile(np.zeros((200, 3)), dt_s=1e-3, omega0_rad_s=w0)
    for strategy in ("pseudo_inverse", "nonnegative_qp"):
        r = simulate(traj, strategy=strategy)
        assert np.all(r.forces_N == 0.0)
        assert np.allclose(r.omega_rad_s, w0, atol=1e-15, rtol=0)
        # Free rotation about a fixed axis: R(t) = exp(ω t).
        expected = Rotation.from_rotvec(np.outer(r.times, w0))
        assert np.allclose((Rotation.from_matrix(r.rotation) * expected.inv()).magnitude(), 0.0, atol=1e-12)


def test_rotation_stays_orthonormal_over_ten_thousand_steps(model):
    # A tumbling motion: torque and velocity not parallel, so the axis changes every step.
    R = Rotation.identity()
    w = np.array([5.0, -3.0, 2.0])
    worst = 0.0
    for k in range(10_000):
        torque = 0.01 * np.array([np.sin(1e-3 * k), np.cos(2e-3 * k), 0.5])
        R, w = step(R, w, torque, 1e-4, model.inertia_kg_mm2, 0.0)
        if k % 100 == 0:
            M = R.as_matrix()
            worst = max(worst, np.abs(M.T @ M - np.eye(3)).max(), abs(np.linalg.det(M) - 1.0))
    M = R.as_matrix()
    worst = max(worst, np.abs(M.T @ M - np.eye(3)).max())
    assert worst < 1e-13
    assert np.linalg.norm(w) > 1.0  # it really moved


def test_simulator_orientation_stays_orthonormal(model):
    traj = acceleration_profile(np.tile([20.0, -10.0, 30.0], (2000, 1)), dt_s=1e-4, omega0_rad_s=[1.0, 2.0, -1.0])
    r = simulate(traj, strategy="pseudo_inverse")
    assert r.orthonormality_error.max() < 1e-13
    assert np.allclose(np.linalg.norm(r.quaternion, axis=1), 1.0, atol=1e-14)


@pytest.mark.parametrize(("motion", "strategy", "options"), [
    ("adduction", "nonnegative_qp", {}),
    ("adduction", "pseudo_inverse", {"group": "adduction"}),
    ("depression", "pseudo_inverse", {"group": "depression"}),
    ("elevation", "nonnegative_qp", {}),
])
def test_paper_trajectory_reaches_constant_acceleration_angle(model, motion, strategy, options):
    traj = primitive_motion(motion, angle_deg=10.0, duration_s=0.1, dt_s=2e-3)
    alpha = float(traj.acceleration[0] @ traj.axis)
    assert alpha == pytest.approx(2 * np.radians(10.0) / 0.01)
    r = simulate(traj, strategy=strategy, **options)
    assert np.abs(r.residual_n_mm).max() < 1e-12
    expected = 0.5 * alpha * r.times**2
    assert np.allclose(np.radians(r.on_axis_deg), expected, atol=1e-6, rtol=0)
    assert np.radians(r.off_axis_angle_deg).max() < 1e-6
    assert np.allclose(r.omega_rad_s @ traj.axis, alpha * r.times, atol=1e-9)


def test_exact_allocation_follows_the_plan_against_tissue_and_passive_muscles(model):
    traj = primitive_motion("abduction", angle_deg=15.0, dt_s=1e-3)
    r = simulate(traj, physiology=True, tissue=True)
    assert set(r.status_counts()) == {"optimal"}
    assert np.allclose(r.acceleration_rad_s2, r.planned_acceleration_rad_s2, atol=1e-8)
    assert r.on_axis_deg[-1] == pytest.approx(15.0, abs=1e-8)
    # The loads are real: the requested torque is far above the inertial one.
    assert np.abs(r.requested_torque_n_mm).max() > 50 * np.abs(inertial_torque_n_mm(model.inertia_kg_mm2, traj.acceleration)).max()
    assert r.passive_tensions_N.max() > 0
    assert np.all(r.tissue_viscous_n_mm[:, 2] > 0)  # abduction is −z: viscosity pushes back (+z)


def test_two_muscle_depression_drifts_about_z(model):
    traj = primitive_motion("depression", angle_deg=10.0, dt_s=1e-2)
    r = simulate(traj, strategy="pseudo_inverse", muscles_off=["LR", "MR", "SR", "IO"])
    assert set(r.status_counts()) == {"unattainable"}
    assert np.all(r.forces_N[:, [model.index(m) for m in ("LR", "MR", "SR", "IO")]] == 0.0)
    assert r.off_axis_deg[-1, 2] < -0.1  # clockwise about z, as the paper says
    three = simulate(traj, strategy="pseudo_inverse", group="depression")
    assert three.off_axis_angle_deg[-1] < 1e-9


def test_per_muscle_torques_sum_to_produced_torque(model):
    traj = primitive_motion("intorsion", angle_deg=8.0, dt_s=1e-2)
    r = simulate(traj, physiology=True)
    assert np.allclose(r.muscle_torque_n_mm.sum(axis=1), r.produced_torque_n_mm, atol=1e-12)
    assert np.allclose(r.requested_torque_n_mm - r.produced_torque_n_mm, r.residual_n_mm)
    assert np.allclose(r.tensions_N, r.active_tensions_N + r.passive_tensions_N)
    assert np.all(r.length_change_mm[0] == 0.0)


def test_gaze_profile_is_tracked(model):
    traj = gaze_profile([0.0, 0.05, 0.1], [[0.0, 0.0], [5.0, 3.0], [10.0, 0.0]], dt_s=1e-3)
    r = simulate(traj)
    assert r.tracking_error_deg.max() < 0.01
    end = Rotation.from_matrix(r.rotation[-1])
    from allocator.geometry import listing_rotation_matrices

    target = Rotation.from_matrix(listing_rotation_matrices(np.array([10.0]), np.array([0.0]))[0])
    assert np.degrees((end * target.inv()).magnitude()) < 0.01


def test_left_eye_axes_are_mirrored():
    assert np.allclose(motion_axis("adduction", "left"), [0, 0, -1])
    assert np.allclose(motion_axis("extorsion", "left"), [0, -1, 0])
    assert np.allclose(motion_axis("elevation", "left"), [1, 0, 0])


def test_trajectory_errors_name_the_field():
    with pytest.raises(OptionError) as e:
        primitive_motion("wink")
    assert e.value.field == "motion" and "adduction" in e.value.choices
    with pytest.raises(OptionError) as e:
        primitive_motion("adduction", dt_s=0.03)
    assert e.value.field == "dt_s"
    with pytest.raises(OptionError) as e:
        primitive_motion("adduction", acceleration_rad_s2=-1.0)
    assert e.value.field == "acceleration_rad_s2"
    with pytest.raises(OptionError) as e:
        acceleration_profile(np.zeros((3, 2)), dt_s=1e-3)
    assert e.value.field == "acceleration_rad_s2"
    with pytest.raises(OptionError) as e:
        simulate("not a trajectory")
    assert e.value.field == "trajectory"


def test_table_round_trip(tmp_path, model):
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    r = simulate(primitive_motion("extorsion", dt_s=2e-2), strategy="pseudo_inverse", group="extorsion")
    pq_path = r.write(tmp_path / "x.parquet")
    t = pq.read_table(pq_path)
    assert t.num_rows == r.n_steps + 1
    assert np.allclose(t.column("force_IO_N").to_numpy()[:-1], r.forces_N[:, model.index("IO")])
    assert np.isnan(t.column("force_IO_N").to_numpy()[-1])
    assert "summary" in {k.decode() for k in t.schema.metadata}
    c = pacsv.read_csv(r.write(tmp_path / "x.csv"))
    assert np.allclose(c.column("t_s").to_numpy(), r.times)
    with pytest.raises(OptionError) as e:
        r.write(tmp_path / "x.xlsx")
    assert e.value.choices == ("parquet", "csv")
