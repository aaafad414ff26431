"""Cross-validation against OpenSim 4.6 itself (the ``opensim`` package, a test extra).

* Path lengths and moment arms of the UPAT model vs ``Muscle.getLength`` and
  ``GeometryPath.computeMomentArm`` at 40 seeded orientations within ±35° per coordinate: ≤ 1e-6 mm with
  the wrap objects as OpenSim ``WrapSphere``s (the semantics of our ``opensim_sphere`` mode). UPAT's own
  ``WrapEllipsoid``s (equal radii) go through OpenSim's iterative ellipsoid algorithm, which differs from
  the exact sphere by a few µm; that figure is checked too.
* ``nonnegative_qp`` vs ``StaticOptimization`` (activation exponent 2, ``use_muscle_physiology`` false,
  activations in [0, 1], convergence 1e-10, min control set back to 0 after the 3.x upgrade) on a saccade
  and a smooth movement, both sides given the torque StaticOptimization balances (what its activations
  produce on the right-eye coordinates; for the fast saccade, which it cannot balance mid-way, the torque it
  balances with the muscles 20× stronger, which does not change the requirement since
  ``use_muscle_physiology`` is off).
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from allocator.opensim import static_optimization
from allocator import EyeModel, allocate_batch
from allocator.opensim import OsimPluginWarning, strip_plugins, write_storage

osim = pytest.importorskip("opensim")

UPAT = Path(__file__).resolve().parents[2] / "data" / "upat" / "UPAT_Eye_Model_Passive_Pulleys_v3.osim"
N_ORIENTATIONS = 40
STRONG = 20.0


def _as_spheres(src: Path, dst: Path) -> None:
    """The same model with every WrapEllipsoid of equal radii written as a WrapSphere of that radius."""
    tree = ET.parse(src)
    for w in tree.getroot().iter("WrapEllipsoid"):
        dims = [float(x) for x in w.find("dimensions").text.split()]
        assert max(dims) == min(dims)
        w.tag = "WrapSphere"
        w.remove(w.find("dimensions"))
        ET.SubElement(w, "radius").text = repr(dims[0])
    tree.write(dst, encoding="UTF-8", xml_declaration=True)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("opensim")
    clean, spheres = d / "upat_clean.osim", d / "upat_spheres.osim"
    strip_plugins(UPAT, clean)
    _as_spheres(clean, spheres)
    return {"dir": d, "clean": clean, "spheres": spheres}


def _osim_model(path: Path, strength: float = 1.0):
    osim.Logger.setLevelString("error")
    m = osim.Model(str(path))
    for i in range(m.getMuscles().getSize()):
        mu = m.getMuscles().get(i)
        mu.setMinControl(0.0)  # the 3.x → 4.x upgrade sets 0.01
        mu.setMaxIsometricForce(mu.getMaxIsometricForce() * strength)
    return m


def _ours(path: Path) -> EyeModel:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OsimPluginWarning)
        return EyeModel.from_osim(path)


def _compare_paths(osim_path: Path, ours: EyeModel) -> tuple[float, float]:
    m = _osim_model(osim_path)
    state = m.initSystem()
    coords = [m.getCoordinateSet().get(c) for c in ours.joint.coordinates]
    muscles = [m.getMuscles().get(ours.joint.muscle_names[k]) for k in ours.muscles]
    q_all = np.radians(np.random.default_rng(20260415).uniform(-35.0, 35.0, (N_ORIENTATIONS, 3)))
    err_len = err_arm = 0.0
    for q in q_all:
        for c, v in zip(coords, q):
            c.setValue(state, float(v), False)
        m.assemble(state)
        m.realizePosition(state)
        length = np.array([mu.getLength(state) for mu in muscles]) * 1e3
        arms = np.array([[mu.getGeometryPath().computeMomentArm(state, c) for mu in muscles] for c in coords]) * 1e3
        paths = ours.paths_at(ours.joint.rotations(q[None]))
        # Moment arm about a coordinate: the λ-free moment column on that coordinate's angular-velocity axis.
        our_arms = ours.joint.velocity_axes(q[None])[0] @ paths.moment[0].T
        err_len = max(err_len, float(np.abs(length - paths.length[0]).max()))
        err_arm = max(err_arm, float(np.abs(arms - our_arms).max()))
    return err_len, err_arm


def test_osim_4x_layout_reads_the_same(files):
    m = _osim_model(files["clean"])
    v4 = files["dir"] / "upat_4x.osim"
    m.printToXML(str(v4))
    assert 'Version="4' in v4.read_text()[:200]
    a, b = _ours(files["clean"]), _ours(v4)
    for attr in ("origin", "insertion", "pulley", "lam", "max_force", "optimal_fiber_length", "tendon_slack_length",
                 "wrap_centre", "wrap_sphere_radius"):
        np.testing.assert_allclose(getattr(b, attr), getattr(a, attr), rtol=0, atol=1e-12, err_msg=attr)
    np.testing.assert_array_equal(b.joint.axes, a.joint.axes)
    assert b.joint.coordinates == a.joint.coordinates


def test_lengths_and_moment_arms_match_opensim_wrapsphere(files):
    err_len, err_arm = _compare_paths(files["spheres"], _ours(files["spheres"]))
    assert err_len <= 1e-6 and err_arm <= 1e-6, (err_len, err_arm)


def test_upat_wrap_ellipsoid_differs_by_microns_only(files):
    """OpenSim's WrapEllipsoid (used by UPAT as published) is iterative; with equal radii it is the sphere to
    within a few micrometres (measured 5.9e-3 mm in length, 8.6e-4 mm in moment arm at these orientations)."""
    err_len, err_arm = _compare_paths(files["clean"], _ours(files["clean"]))
    assert err_len < 1e-2 and err_arm < 2e-3, (err_len, err_arm)


# ----------------------------------------------------------------- StaticOptimization


def _motion(kind: str) -> tuple[np.ndarray, np.ndarray]:
    """(times s, right-eye coordinates rad (N, 3) in joint order add_abd, sup_inf, inc_exc)."""
    if kind == "saccade":  # 15° adduction, minimum jerk in 50 ms, then fixation
        t = np.linspace(0.0, 0.1, 101)
        s = np.clip(t / 0.05, 0.0, 1.0)
        q = np.zeros((t.size, 3))
        q[:, 0] = np.radians(15.0) * (10 * s**3 - 15 * s**4 + 6 * s**5)
    elif kind == "smooth":  # oblique smooth pursuit, 2 Hz
        t = np.linspace(0.0, 0.2, 101)
        q = np.column_stack([np.radians(10.0) * np.sin(2 * np.pi * 2 * t),
                             np.radians(5.0) * np.sin(2 * np.pi * 2 * t + np.pi / 3),
                             np.radians(2.0) * np.sin(2 * np.pi * 2 * t)])
    else:  # "fast": 30° in 8 ms — beyond the muscles' strength mid-saccade
        t = np.linspace(0.0, 0.03, 61)
        s = np.clip(t / 0.008, 0.0, 1.0)
        q = np.zeros((t.size, 3))
        q[:, 0] = np.radians(30.0) * (10 * s**3 - 15 * s**4 + 6 * s**5)
    return t, q


def _static_optimization(path: Path, mot: Path, t_end: float, names: list[str], strength: float = 1.0) -> np.ndarray:
    return static_optimization(_osim_model(path, strength), mot, t_end, names)


@pytest.fixture(scope="module")
def so_runs(files):
    ours = _ours(files["spheres"])
    names = [ours.joint.muscle_names[k] for k in ours.muscles]
    out = {}
    for kind in ("saccade", "smooth", "fast"):
        t, q = _motion(kind)
        cols = {c: np.degrees(q[:, k]) for k, c in enumerate(ours.joint.coordinates)}
        # UPAT couples the left eye to the right (CoordinateCouplerConstraint l = r): give it the same motion.
        cols.update({"l" + c[1:]: v for c, v in list(cols.items())})
        mot = files["dir"] / f"{kind}.mot"
        write_storage(mot, t, cols, in_degrees=True, name=kind)
        act = _static_optimization(files["spheres"], mot, float(t[-1]), names)
        assert act.shape == (t.size, 6)
        R = ours.joint.rotations(q)
        moment = ours.paths_at(R).moment  # (N, n, 3) mm
        produced = np.einsum("Nn,n,Nni->Ni", act, ours.max_force, moment)  # N·mm, head frame
        out[kind] = {"t": t, "R": R, "act": act, "produced": produced}
        if kind == "fast":
            strong = _static_optimization(files["spheres"], mot, float(t[-1]), names, strength=STRONG)
            out[kind]["required"] = np.einsum("Nn,n,Nni->Ni", strong, STRONG * ours.max_force, moment)
    return ours, out


@pytest.mark.parametrize("kind", ["saccade", "smooth"])
def test_nonnegative_qp_matches_static_optimization(so_runs, kind):
    ours, runs = so_runs
    r = runs[kind]
    res = allocate_batch(r["produced"], strategy="nonnegative_qp", model=ours, gazes=r["R"])
    assert set(res.status) == {"optimal"}
    act = np.asarray(res.forces) / ours.max_force[0]  # activation = λF / F_max,i = F / F_max,LR
    diff = np.abs(act - r["act"]).max()
    assert diff <= 1e-5, diff
    assert r["act"].max() > 0.1  # the movement loads the muscles (not a trivial agreement at zero)


def test_unattainable_frames_least_torque_error(so_runs):
    """Mid fast-saccade the torque exceeds what activations ≤ 1 give. OpenSim reports the optimisation as
    failed and returns activations with some at their bound 1; we return status ``unattainable`` with the
    least torque error: our residual is never larger than OpenSim's, and equal frames agree where attainable."""
    ours, runs = so_runs
    r = runs["fast"]
    res = allocate_batch(r["required"], strategy="nonnegative_qp", model=ours, gazes=r["R"])
    status = np.asarray(res.status)
    bad = status == "unattainable"
    assert 0 < bad.sum() < len(status)
    ours_err = np.linalg.norm(np.asarray(res.residual), axis=1)
    so_err = np.linalg.norm(r["required"] - r["produced"], axis=1)
    assert np.all(ours_err[bad] <= so_err[bad] + 1e-9)
    assert np.all(so_err[bad] > 1.0)  # OpenSim misses these torques by more than 1 N·mm
    assert np.isclose(r["act"][bad].max(), 1.0, atol=1e-6)
    act = np.asarray(res.forces) / ours.max_force[0]
    good = ~bad
    # Where OpenSim balanced the torque, the strong model gives the same requirement (to its own precision:
    # measured 4e-6 N·mm).
    np.testing.assert_allclose(r["produced"][good], r["required"][good], rtol=0, atol=1e-5)
    assert np.abs(act[good] - r["act"][good]).max() <= 1e-5


def test_written_sto_opens_in_opensim(tmp_path):
    """A simulate .sto (activations and forces) reads back through OpenSim's own Storage and TimeSeriesTable."""
    from allocator.dynamics import simulate
    from allocator.opensim import read_motion, simulation_storage

    model = EyeModel.named("upat")
    t, q = _motion("saccade")
    write_storage(tmp_path / "s.mot", t, {c: np.degrees(q[:, k]) for k, c in enumerate(model.joint.coordinates)},
                  in_degrees=True)
    r = simulate(read_motion(tmp_path / "s.mot", model).trajectory(dt_s=1e-3), model=model, tissue=True)
    path = simulation_storage(r, model, tmp_path / "out.sto", what="both")
    table = osim.TimeSeriesTable(str(path))
    assert table.getNumRows() == r.times.size - 1 and table.getNumColumns() == 12
    assert table.getColumnLabel(0) == "r_Lateral_Rectus.activation"
    assert table.getTableMetaDataAsString("inDegrees") == "no"
    col = table.getDependentColumn("r_Medial_Rectus.activation")
    mr = np.array([col[i] for i in range(table.getNumRows())])
    np.testing.assert_allclose(mr, np.asarray(r.active_tensions_N)[:, 1] / model.max_force[1], rtol=1e-15, atol=0)
