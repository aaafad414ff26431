"""OpenSim interoperability without OpenSim itself: .osim reading, the opensim_sphere wrap, .mot/.sto I/O."""

from __future__ import annotations

import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from allocator import EyeModel, ModelError, allocate
from allocator.cli import main
from allocator.opensim import (
    OsimPluginWarning,
    read_motion,
    read_storage,
    strip_plugins,
    write_storage,
)

# An unchanged copy of the UPAT model (CC BY 4.0, attribution in tests/data/upat/README.md).
UPAT = Path(__file__).resolve().parents[2] / "data" / "upat" / "UPAT_Eye_Model_Passive_Pulleys_v3.osim"


def _load(path=UPAT, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OsimPluginWarning)
        return EyeModel.from_osim(path, **kw)


def test_upat_reads_with_a_plugin_warning_and_derived_frame():
    with pytest.warns(OsimPluginWarning, match="FixationController"):
        m = EyeModel.from_osim(UPAT)
    assert m.muscles == ("LR", "MR", "SR", "IR", "SO", "IO") and m.wrap == "opensim_sphere"
    # OpenSim: x anterior, y superior, z right → head: x = z_osim, y = x_osim, z = y_osim (derived, not assumed).
    np.testing.assert_array_equal(m.joint.head_from_osim, [[0, 0, 1], [1, 0, 0], [0, 1, 0]])
    assert m.joint.coordinates == ("r_eye_add_abd", "r_eye_sup_inf", "r_eye_inc_exc")
    # add_abd about superior (+ = adduction), sup_inf about temporal (+ = elevation), inc_exc about anterior.
    np.testing.assert_array_equal(m.joint.axes, [[0, 0, 1], [1, 0, 0], [0, 1, 0]])
    # LR insertion (0.0065, 0, 0.0101) m → (10.1, 6.5, 0) mm; temporal and anterior.
    np.testing.assert_allclose(m.insertion[0], [10.1, 6.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(m.max_force, [1.471, 1.574, 1.1768, 1.4269, 0.6031, 0.559])
    np.testing.assert_allclose(m.lam, m.max_force / 1.471)
    np.testing.assert_allclose(m.optimal_fiber_length, [48.98, 40.84, 44.87, 45.49, 39.56, 41.10])
    np.testing.assert_allclose(m.tendon_slack_length, [8.4, 3.8, 5.4, 4.8, 26.5, 1.5])
    np.testing.assert_allclose(m.wrap_sphere_radius, 12.0)
    assert m.globe_mass_g == pytest.approx(7.5) and m.globe_radius_mm == pytest.approx(12.0)
    # Anatomical sense of the moments in primary position: LR abducts (−z), MR adducts, SR elevates.
    G = m.moment_matrix()
    assert G[2, 0] < -10 and G[2, 1] > 10 and G[0, 2] > 5 and G[0, 3] < -5


def test_bundled_upat_equals_the_file():
    b, f = EyeModel.named("upat"), _load()
    for a in ("origin", "insertion", "pulley", "lam", "max_force", "wrap_centre", "wrap_sphere_radius"):
        np.testing.assert_array_equal(getattr(b, a), getattr(f, a))
    assert "CC BY 4.0" in b.sources["licence"] and "Filip" in b.sources["authors"]
    np.testing.assert_allclose(b.moment_matrix({"horizontal_deg": 10, "vertical_deg": 5}),
                               f.moment_matrix({"horizontal_deg": 10, "vertical_deg": 5}))
    r = allocate([0, 0, 2.0], model="upat")
    assert r.status == "optimal" and np.abs(r.residual).max() < 1e-9


def test_muscle_name_mapping_and_errors(tmp_path):
    text = UPAT.read_text().replace("r_Lateral_Rectus", "RLR")
    p = tmp_path / "renamed.osim"
    p.write_text(text)
    with pytest.raises(ModelError, match="no force named 'r_Lateral_Rectus'") as exc:
        _load(p)
    assert "RLR" in exc.value.choices
    m = _load(p, muscle_names={"LR": "RLR"})
    assert m.joint.muscle_names["LR"] == "RLR"
    np.testing.assert_allclose(m.insertion, _load().insertion)
    with pytest.raises(ModelError, match="muscle_names.XX"):
        _load(p, muscle_names={"XX": "RLR"})


@pytest.mark.parametrize(("old", "new", "match"), [
    ("<dimensions> 0.012 0.012 0.012</dimensions>", "<dimensions> 0.012 0.013 0.012</dimensions>", "unequal radii"),
    ("<quadrant>all</quadrant>", "<quadrant>+x</quadrant>", "quadrant"),
])
def test_unsupported_wrap_objects_name_themselves(tmp_path, old, new, match):
    p = tmp_path / "bad.osim"
    p.write_text(UPAT.read_text().replace(old, new, 1))
    with pytest.raises(ModelError, match=match) as exc:
        _load(p)
    assert "right_eye_wrap" in str(exc.value)


def test_wrap_cylinder_is_rejected(tmp_path):
    text = re.sub(r"<WrapEllipsoid name=\"right_eye_wrap\">(.*?)</WrapEllipsoid>",
                  r'<WrapCylinder name="right_eye_wrap">\1</WrapCylinder>', UPAT.read_text(), count=1, flags=re.S)
    p = tmp_path / "cyl.osim"
    p.write_text(text)
    with pytest.raises(ModelError, match="WrapCylinder") as exc:
        _load(p)
    assert exc.value.choices == ("WrapSphere", "WrapEllipsoid with equal radii")


def test_strip_plugins_and_left_eye_missing(tmp_path):
    out = tmp_path / "clean.osim"
    removed = strip_plugins(UPAT, out)
    assert removed == ["FixationController 'fixation_controller' in ControllerSet"]
    with warnings.catch_warnings():
        warnings.simplefilter("error", OsimPluginWarning)
        EyeModel.from_osim(out)
    with pytest.raises(ModelError, match="l_Lateral_Rectus"):
        _load(eye="left")


def test_opensim_sphere_semantics_by_hand():
    """Insertion off the sphere: P → T₁ → arc → T₂ → I, tangents of the right lengths; no wrap when the
    segment misses the sphere; the moment is −dL/dθ (finite differences)."""
    m = EyeModel.named("upat")
    P = m.paths({"horizontal_deg": 0, "vertical_deg": 0})
    assert P.wraps[0].all()
    r = m.wrap_sphere_radius
    t1 = P.tangent[0]
    np.testing.assert_allclose(np.linalg.norm(t1, axis=1), r)
    # T₁ is a tangent point: (P − T₁) ⟂ T₁.
    np.testing.assert_allclose(np.einsum("ni,ni->n", m.pulley - t1, t1), 0, atol=1e-12)
    # −dL/dθ about each head axis equals the moment (central differences).
    from scipy.spatial.transform import Rotation
    R0 = Rotation.from_rotvec([0.1, -0.05, 0.2]).as_matrix()
    mom = m.paths_at(R0[None]).moment[0]
    h = 1e-6
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        Lp = m.paths_at((Rotation.from_rotvec(e).as_matrix() @ R0)[None]).length[0]
        Lm = m.paths_at((Rotation.from_rotvec(-e).as_matrix() @ R0)[None]).length[0]
        np.testing.assert_allclose(-(Lp - Lm) / (2 * h), mom[:, k], atol=1e-6)
    # Far enough into its own field the LR leaves the sphere; straight pull from the insertion then.
    # (60° abduction is past the user-input gaze limit, so the rotation goes to the geometry directly.)
    far = m.paths_at(Rotation.from_euler("z", -60, degrees=True).as_matrix()[None])
    assert not far.wraps[0, 0]
    np.testing.assert_allclose(far.tangent[0, 0], far.insertion[0, 0])


def test_storage_round_trip_and_motion(tmp_path):
    m = EyeModel.named("upat")
    t = np.linspace(0, 0.05, 11)
    cols = {"r_eye_add_abd": 10 * t / 0.05, "r_eye_sup_inf": -5 * t / 0.05, "r_eye_inc_exc": 0 * t}
    write_storage(tmp_path / "deg.mot", t, cols, in_degrees=True, name="test")
    write_storage(tmp_path / "rad.sto", t, {k: np.radians(v) for k, v in cols.items()}, in_degrees=False)
    st = read_storage(tmp_path / "deg.mot")
    assert st.in_degrees and st.labels == ("time", *cols) and st.name == "test"
    a, b = read_motion(tmp_path / "deg.mot", m), read_motion(tmp_path / "rad.sto", m)
    np.testing.assert_allclose(a.rotations, b.rotations, atol=1e-14)
    # Body-fixed order add_abd (about superior), then sup_inf (about the turned temporal axis).
    from scipy.spatial.transform import Rotation
    want = Rotation.from_euler("ZX", [10, -5], degrees=True).as_matrix()
    np.testing.assert_allclose(a.rotations[-1], want, atol=1e-14)
    # 4.x state-path labels work too.
    write_storage(tmp_path / "v4.sto", t, {f"/jointset/Right_Eye_Joint/{k}/value": np.radians(v) for k, v in cols.items()})
    np.testing.assert_allclose(read_motion(tmp_path / "v4.sto", m).rotations, a.rotations, atol=1e-14)
    with pytest.raises(Exception, match="r_eye_inc_exc"):
        write_storage(tmp_path / "miss.mot", t, {k: v for k, v in cols.items() if k != "r_eye_inc_exc"}, in_degrees=True)
        read_motion(tmp_path / "miss.mot", m)
    with pytest.raises(Exception, match="joint"):
        read_motion(tmp_path / "deg.mot", EyeModel.default())


def test_cli_osim_mot_to_sto(tmp_path, capsys):
    t = np.linspace(0, 0.04, 41)
    s = t / 0.04
    jerk = 10 * s**3 - 15 * s**4 + 6 * s**5  # minimum-jerk 8° adduction
    write_storage(tmp_path / "in.mot", t, {"r_eye_add_abd": 8 * jerk, "r_eye_sup_inf": 0 * t,
                                            "r_eye_inc_exc": 0 * t}, in_degrees=True)
    rc = main(["simulate", "--profile", str(tmp_path / "in.mot"), "--model", str(UPAT), "--dt", "0.001",
               "--out", str(tmp_path / "sim.csv"), "--no-plot", "--sto", str(tmp_path / "out.sto")])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    st = read_storage(summary["sto"])
    assert st.labels[1] == "r_Lateral_Rectus.activation" and "r_Medial_Rectus" in st.labels
    assert st.header["inDegrees"] == "no" and st.data.shape == (40, 13)
    act = st.data[:, 1:7]
    assert act.min() >= 0 and act.max() <= 1
    # The MR (adductor) accelerates the adducting motion, the LR (abductor) brakes it.
    assert act[:10, 1].max() > 0.01 and act[:10, 1].max() > 10 * act[:10, 0].max()
    assert act[-10:, 0].max() > 0.01
    rc = main(["hold", "--motion-file", str(tmp_path / "in.mot"), "--time", "0.04", "--model", "upat", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] in ("optimal", "unattainable")
    # A time past the motion's last row is refused (it used to hold the last row in silence).
    assert main(["hold", "--motion-file", str(tmp_path / "in.mot"), "--time", "5", "--model", "upat"]) == 2
    err = capsys.readouterr().err
    assert "time: 5 s is outside the motion in.mot (0 to 0.04 s, 41 rows)" in err
    assert len(err.strip().splitlines()) == 1
    # Within half a sample of the span is the edge row, and the table names the row it held.
    assert main(["hold", "--motion-file", str(tmp_path / "in.mot"), "--time", "0.0404", "--model", "upat"]) == 0
    assert "row 41 (t=0.04 s, nearest 0.0404 s)" in " ".join(capsys.readouterr().out.split())


def test_mot_profile_follows_the_interpolation_asked_for(tmp_path, capsys):
    """``--interpolation`` applies to an OpenSim motion as to a gaze profile: pchip starts at rest, the
    rotation spline does not; the CLI's summary names the one used. Where nothing is interpolated
    (``--motion``, an acceleration profile) the option is refused, never ignored."""
    t = np.linspace(0, 0.04, 9)
    s = t / 0.04
    write_storage(tmp_path / "in.mot", t, {"r_eye_add_abd": 8 * (10 * s**3 - 15 * s**4 + 6 * s**5),
                                            "r_eye_sup_inf": 0 * t, "r_eye_inc_exc": 0 * t}, in_degrees=True)
    motion = read_motion(tmp_path / "in.mot", _load())
    pchip, spline = motion.trajectory(1e-3), motion.trajectory(1e-3, interpolation="spline")
    assert np.allclose(pchip.omega0, 0, atol=1e-12)
    assert np.linalg.norm(spline.omega0) > 1e-3
    assert not np.allclose(pchip.acceleration, spline.acceleration)
    summaries = {}
    for interp in ("pchip", "spline"):
        assert main(["simulate", "--profile", str(tmp_path / "in.mot"), "--model", "upat", "--interpolation", interp,
                     "--out", str(tmp_path / f"{interp}.csv"), "--no-plot"]) == 0
        summaries[interp] = json.loads(capsys.readouterr().out)
        assert f"({interp} interpolation)" in summaries[interp]["trajectory"]["description"]
    assert summaries["pchip"]["max_tension_N"] != summaries["spline"]["max_tension_N"]
    assert main(["simulate", "--motion", "adduction", "--interpolation", "spline", "--out", str(tmp_path / "m.csv")]) == 2
    assert "--interpolation: applies to --profile" in capsys.readouterr().err
    (tmp_path / "acc.csv").write_text("t_s,alpha_x_rad_s2,alpha_y_rad_s2,alpha_z_rad_s2\n0,0,0,1\n0.01,0,0,1\n")
    assert main(["simulate", "--profile", str(tmp_path / "acc.csv"), "--interpolation", "pchip",
                 "--out", str(tmp_path / "a.csv"), "--no-plot"]) == 2
    assert "interpolation: acc.csv is an acceleration profile" in capsys.readouterr().err
    assert main(["simulate", "--profile", str(tmp_path / "acc.csv"), "--out", str(tmp_path / "a.csv"), "--no-plot"]) == 0


def _listing_motion(path, n=9):
    """A .mot whose orientations obey Listing's law: the Listing matrices decomposed in UPAT's joint order
    (add_abd about superior, then sup_inf about the turned temporal axis, then inc_exc about anterior)."""
    from scipy.spatial.transform import Rotation

    from allocator.geometry import listing_rotation_matrices
    h, v = np.linspace(-20, 20, n), np.linspace(10, -15, n)
    q = Rotation.from_matrix(listing_rotation_matrices(h, v)).as_euler("ZXY", degrees=True)
    t = np.linspace(0, 0.08, n)
    write_storage(path, t, dict(zip(("r_eye_add_abd", "r_eye_sup_inf", "r_eye_inc_exc"), q.T)), in_degrees=True)
    return t, h, v


def test_motion_requests_and_compare_sto(tmp_path, capsys):
    from allocator.opensim import fick_from_rotations, motion_requests
    m = EyeModel.named("upat")
    t, h, v = _listing_motion(tmp_path / "listing.mot")
    mot = read_motion(tmp_path / "listing.mot", m)
    np.testing.assert_allclose(fick_from_rotations(mot.rotations), np.column_stack([h, v]), atol=1e-9)
    req = motion_requests(mot, m, stiffness=2.0)
    np.testing.assert_allclose(np.linalg.norm(req.torques, axis=1),
                               2.0 * np.arccos((np.trace(mot.rotations, axis1=1, axis2=2) - 1) / 2), atol=1e-12)
    # Torsion off Listing's law is refused, naming the row.
    q = np.column_stack([mot.q_rad[:, 0], mot.q_rad[:, 1], mot.q_rad[:, 2] + np.radians(2.0)])
    write_storage(tmp_path / "torsion.sto", t, dict(zip(m.joint.coordinates, q.T)))
    with pytest.raises(Exception, match=r"motion\[0\].*Listing"):
        motion_requests(read_motion(tmp_path / "torsion.sto", m), m)
    rc = main(["compare", "--motion-file", str(tmp_path / "listing.mot"), "--model", "upat", "--strategies",
               "nonnegative_qp", "pseudo_inverse", "--out", str(tmp_path / "cmp"), "--no-plots", "--quiet", "--sto"])
    assert rc == 0
    st = read_storage(tmp_path / "cmp" / "nonnegative_qp.sto")
    np.testing.assert_allclose(st.times, t)
    assert st.labels[1:7] == tuple(f"{m.joint.muscle_names[k]}.activation" for k in m.muscles)
    # Activations are the batch API's tensions over each muscle's maximum force.
    from allocator import allocate_batch
    b = allocate_batch(req.torques * (2.225 / 2.0), model=m, gazes=mot.rotations)
    np.testing.assert_allclose(st.data[:, 1:7], np.asarray(b.tensions) / m.max_force, atol=1e-9)
    assert (tmp_path / "cmp" / "pseudo_inverse.sto").exists()


def test_opensim_fields_round_trip_and_validation():
    m = EyeModel.named("upat")
    again = EyeModel.from_dict(m.to_dict())
    assert again.content_hash == m.content_hash and again.joint.coordinates == m.joint.coordinates
    left = m.mirrored()
    assert left.joint is None and left.wrap_centre is not None
    np.testing.assert_allclose(left.moment_matrix()[0], m.moment_matrix()[0])  # elevation column unchanged
    d = m.to_dict()
    del d["muscles"][2]["wrap_radius_mm"]
    with pytest.raises(ModelError, match="muscles.SR.wrap_radius_mm"):
        EyeModel.from_dict(d)
    with pytest.raises(ModelError, match="wrap_centre_mm"):
        EyeModel.default().with_wrap("opensim_sphere")


def _left_eye_file(path):
    """UPAT with the right eye's muscles and wrap spheres mirrored onto its (muscle-less) left eye: ground
    points reflected in the midsagittal plane z = −0.031 m, eye points in the eye's own z = 0 plane."""
    import copy
    import xml.etree.ElementTree as ET
    tree = ET.parse(UPAT)
    model = tree.getroot().find("Model")
    bodies = {b.get("name"): b for b in model.iter("Body")}
    left_wraps = copy.deepcopy(bodies["r_eye"].find("WrapObjectSet"))
    for w in left_wraps.iter():
        if w.get("name", "").startswith("right_eye_wrap"):
            w.set("name", "left" + w.get("name")[5:])
    bodies["l_eye"].append(left_wraps)
    forces = model.find("ForceSet").find("objects")
    for f in [f for f in forces if f.get("name", "").startswith("r_") and f.find("GeometryPath") is not None]:
        g = copy.deepcopy(f)
        g.set("name", "l_" + f.get("name")[2:])
        for pt in g.iter("PathPoint"):
            x, y, z = (float(v) for v in pt.find("location").text.split())
            on_eye = pt.find("body").text.strip() == "r_eye"
            pt.find("location").text = f"{x!r} {y!r} {(-z if on_eye else -0.062 - z)!r}"
            if on_eye:
                pt.find("body").text = "l_eye"
        for w in g.iter("wrap_object"):
            w.text = "left" + w.text.strip()[5:]
        forces.append(g)
    tree.write(path, encoding="UTF-8", xml_declaration=True)


def test_left_eye_is_the_mirror_image(tmp_path):
    _left_eye_file(tmp_path / "both.osim")
    left = _load(tmp_path / "both.osim", eye="left")
    assert left.eye == "left" and left.joint.name == "Left_Eye_Joint"
    assert left.joint.muscle_names["LR"] == "l_Lateral_Rectus"
    want = EyeModel.named("upat").mirrored()
    for a in ("origin", "insertion", "pulley", "wrap_centre", "lam"):
        np.testing.assert_allclose(getattr(left, a), getattr(want, a), rtol=0, atol=1e-12, err_msg=a)
    # Same head axes for both eyes (x = the subject's right): the joint's axes map as for the right eye.
    np.testing.assert_array_equal(left.joint.head_from_osim, EyeModel.named("upat").joint.head_from_osim)
    g = {"horizontal_deg": 12, "vertical_deg": -7}
    np.testing.assert_allclose(left.moment_matrix(g), want.moment_matrix(g), atol=1e-12)


def test_opensim_exports_are_what_they_claim():
    import allocator.opensim as ao
    assert sorted(ao.__all__) == sorted(set(ao.__all__))
    for name in ao.__all__:
        obj = getattr(ao, name)
        assert getattr(obj, "__module__", "allocator.opensim").startswith("allocator.opensim"), name
    assert callable(EyeModel.from_osim) and "opensim_sphere" in __import__("allocator.model").model.WRAPS


# ------------------------------------------------------------------ refused silently before (issue 21)
@pytest.mark.parametrize("value, nth", [("0", 0), ("0.0", 1), ("-1.2", 2), ("0", 3)])
def test_a_non_positive_max_isometric_force_is_a_model_error_naming_the_muscle(tmp_path, value, nth):
    text = UPAT.read_text()
    found = [m.start() for m in re.finditer(r"<max_isometric_force>[^<]*</max_isometric_force>", text)]
    s = found[nth]
    e = text.index("</max_isometric_force>", s) + len("</max_isometric_force>")
    p = tmp_path / "zero.osim"
    p.write_text(text[:s] + f"<max_isometric_force>{value}</max_isometric_force>" + text[e:])
    with pytest.raises(ModelError, match=r"max_isometric_force.*must be > 0 N") as exc:
        _load(p)
    muscle = re.findall(r'Muscle name="([^"]+)"', text[:s])[-1]
    assert f"muscles.{muscle}.max_isometric_force" in str(exc.value)


@pytest.mark.parametrize("name", ["r_Lateral_Rectus", "r_Medial_Rectus"])
def test_a_muscle_defined_twice_is_a_model_error(tmp_path, name):
    text = UPAT.read_text()
    s = text.index(f'<Millard2012EquilibriumMuscle name="{name}">')
    e = text.index("</Millard2012EquilibriumMuscle>", s) + len("</Millard2012EquilibriumMuscle>")
    p = tmp_path / "twice.osim"
    p.write_text(text[:e] + "\n" + text[s:e] + text[e:])
    with pytest.raises(ModelError, match="defined twice") as exc:
        _load(p)
    assert f"muscles.{name}" in str(exc.value)


def test_a_motion_with_a_column_twice_is_refused_naming_it(tmp_path):
    """Issue 21: duplicated columns in a .mot were accepted silently (the first one won)."""
    from allocator import OptionError

    t = np.linspace(0, 0.01, 3)
    p = tmp_path / "twice.mot"
    p.write_text("twice\nnRows=3\nnColumns=3\ninDegrees=yes\nendheader\ntime\tr_eye_add_abd\tr_eye_add_abd\n"
                 + "".join(f"{x}\t1.0\t2.0\n" for x in t))
    with pytest.raises(OptionError, match=r"'r_eye_add_abd' appears twice \(columns 2 and 3\)"):
        read_storage(p)


@pytest.mark.parametrize("in_degrees", [False, True])
def test_degrees_read_as_radians_are_refused_naming_the_coordinate(tmp_path, in_degrees):
    """Issue 21: inDegrees=no with angles of 100 (degrees written as radians) was accepted silently as
    100 rad; any coordinate beyond 90° is a unit mistake, refused naming the coordinate and the header."""
    from allocator import GazeError

    m = EyeModel.named("upat")
    t = np.linspace(0, 0.05, 11)
    big = 100.0 if not in_degrees else 400.0
    cols = {"r_eye_add_abd": big * t / 0.05, "r_eye_sup_inf": 0 * t, "r_eye_inc_exc": 0 * t}
    write_storage(tmp_path / "m.mot", t, cols, in_degrees=in_degrees)
    with pytest.raises(GazeError, match=r"reaches .* read as (radians|degrees).*inDegrees") as info:
        read_motion(tmp_path / "m.mot", m)
    assert info.value.field == "motion.r_eye_add_abd"
    ok = {**cols, "r_eye_add_abd": np.radians(30) * t / 0.05}
    write_storage(tmp_path / "ok.mot", t, ok, in_degrees=False)
    assert read_motion(tmp_path / "ok.mot", m).q_rad.max() == pytest.approx(np.radians(30))
