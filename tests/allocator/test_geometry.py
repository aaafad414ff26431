"""G(gaze): Table 1 signs, vectorisation, continuity, Listing's law, the wrap rule, path lengths."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from allocator import GazeError
from allocator.geometry import gaze_rotations, listing_rotation_matrices

# Paper Table 1 (right eye): each muscle's three effects, as signs of (x elevation, y extorsion, z adduction).
TABLE1 = {
    "MR": {"z": +1},
    "LR": {"z": -1},
    "SR": {"x": +1, "y": -1, "z": +1},
    "IR": {"x": -1, "y": +1, "z": +1},
    "SO": {"y": -1, "x": -1, "z": -1},
    "IO": {"y": +1, "x": +1, "z": -1},
}
AX = {"x": 0, "y": 1, "z": 2}


def test_primary_position_signs_match_table1(model):
    G = model.moment_matrix()
    assert G.shape == (3, 6)
    for m, effects in TABLE1.items():
        col = G[:, model.index(m)]
        for ax, sign in effects.items():
            assert np.sign(col[AX[ax]]) == sign, (m, ax, col)
    # Horizontal recti: the first effect dominates by far.
    for m in ("MR", "LR"):
        col = np.abs(G[:, model.index(m)])
        assert col[2] > 20 * max(col[0], col[1])


def test_every_muscle_wraps_in_primary_position(model):
    assert model.paths().wraps.all()


def test_lever_arm_is_wrap_radius_when_wrapping(model):
    G = model.moment_matrix()
    np.testing.assert_allclose(np.linalg.norm(G, axis=0) / model.lam, model.wrap_radius, rtol=1e-12)


def test_vectorised_equals_single(model, rng):
    hv = rng.uniform(-40, 40, size=(25, 2))
    Gb = model.moment_matrix(hv)
    assert Gb.shape == (25, 3, 6)
    for k, (h, v) in enumerate(hv):
        np.testing.assert_allclose(Gb[k], model.moment_matrix({"horizontal_deg": h, "vertical_deg": v}), atol=1e-13)
    lb = model.path_lengths(hv)
    assert lb.shape == (25, 6)
    np.testing.assert_allclose(lb[3], model.path_lengths({"horizontal_deg": hv[3, 0], "vertical_deg": hv[3, 1]}))


@settings(max_examples=40, deadline=None)
@given(h=st.floats(-45, 45), v=st.floats(-45, 45), dh=st.floats(-1, 1), dv=st.floats(-1, 1))
def test_G_is_continuous_in_gaze(model, h, v, dh, dv):
    step = 1e-4
    G0 = model.moment_matrix({"horizontal_deg": h, "vertical_deg": v})
    G1 = model.moment_matrix({"horizontal_deg": h + step * dh, "vertical_deg": v + step * dv})
    # Lipschitz bound: lever arms ≤ ~14 mm, so |dG| ≲ 14 mm × angle (rad) × a small factor.
    assert np.abs(G1 - G0).max() <= 50 * np.radians(step) * 14 + 1e-12


def test_listing_law_line_of_sight_and_axis():
    h = np.array([0.0, 20.0, -30.0, 10.0])
    v = np.array([0.0, 0.0, 15.0, -25.0])
    R = listing_rotation_matrices(h, v)
    los = R @ np.array([0.0, 1.0, 0.0])
    hr, vr = np.radians(h), np.radians(v)
    expect = np.stack([-np.cos(vr) * np.sin(hr), np.cos(vr) * np.cos(hr), np.sin(vr)], axis=1)
    np.testing.assert_allclose(los, expect, atol=1e-12)
    rotvec = Rotation.from_matrix(R).as_rotvec()
    np.testing.assert_allclose(rotvec[:, 1], 0.0, atol=1e-12)  # axis in Listing's (x–z) plane
    # +h = adduction: the line of sight turns nasally (−x for a right eye); +v = elevation.
    assert los[1, 0] < 0 and los[2, 2] > 0


def test_insertion_turns_with_globe_origin_and_pulley_fixed(model):
    g = {"horizontal_deg": 25.0, "vertical_deg": -10.0}
    R, _ = gaze_rotations(g)
    p = model.paths(g)
    np.testing.assert_allclose(p.insertion[0], model.wrap_insertion @ R[0].T, atol=1e-12)
    # Moving the globe changes nothing about origins and pulleys: G depends on them only through
    # the fixed arrays, so a model with a rotated insertion set at primary equals the rotated model.
    d = model.to_dict()
    for k, m in enumerate(d["muscles"]):
        m["insertion_mm"] = (R[0] @ model.insertion[k]).tolist()
    from allocator import EyeModel

    moved = EyeModel.from_dict(d)
    np.testing.assert_allclose(moved.moment_matrix(), model.moment_matrix(g), atol=1e-12)


def test_explicit_rotation_forms_agree(model):
    R = listing_rotation_matrices(np.array([15.0]), np.array([5.0]))[0]
    rv = Rotation.from_matrix(R).as_rotvec(degrees=True)
    Gm = model.moment_matrix({"matrix": R.tolist()})
    Gr = model.moment_matrix({"rotation_vector_deg": rv.tolist()})
    Gf = model.moment_matrix({"horizontal_deg": 15.0, "vertical_deg": 5.0})
    np.testing.assert_allclose(Gm, Gf, atol=1e-12)
    np.testing.assert_allclose(Gr, Gf, atol=1e-12)


def test_left_eye_gaze_keeps_anatomical_meaning(model):
    left = model.mirrored()
    g = {"horizontal_deg": 20.0, "vertical_deg": 10.0}
    M = np.diag([1.0, -1.0, -1.0])
    np.testing.assert_allclose(left.moment_matrix(g), M @ model.moment_matrix(g), atol=1e-12)


def test_wrap_rule_transition_is_continuous(model):
    # In abduction the LR shortens until its insertion passes the tangent point and it stops wrapping;
    # moment and length must not jump where the rule switches.
    hs = np.linspace(-50, -20, 3001)
    paths = model.paths(np.stack([hs, np.zeros_like(hs)], axis=1))
    lr = model.index("LR")
    wraps = paths.wraps[:, lr]
    assert not wraps[0] and wraps[-1], "LR should not wrap at 50° abduction (the gaze limit) and wrap at 20°"
    k = int(np.flatnonzero(np.diff(wraps.astype(int)))[0])
    step = np.radians(hs[1] - hs[0])
    jump_G = np.abs(paths.moment[k + 1, lr] - paths.moment[k, lr]).max()
    jump_L = abs(paths.length[k + 1, lr] - paths.length[k, lr])
    assert jump_G < 20 * step and jump_L < 20 * step


def test_path_length_shortening_in_field_of_action(model):
    # Adduction shortens MR and stretches LR.
    l0 = model.path_lengths()
    l1 = model.path_lengths({"horizontal_deg": 20.0, "vertical_deg": 0.0})
    assert l1[model.index("MR")] < l0[model.index("MR")]
    assert l1[model.index("LR")] > l0[model.index("LR")]
    # Small rotation: dL ≈ −(moment/λ)·dθ (virtual work: a shortening muscle does positive work).
    d = 1e-3
    lp = model.path_lengths({"horizontal_deg": np.degrees(d), "vertical_deg": 0.0})
    lm = model.path_lengths({"horizontal_deg": -np.degrees(d), "vertical_deg": 0.0})
    G = model.moment_matrix()
    np.testing.assert_allclose((lp - lm) / (2 * d), -G[2] / model.lam, rtol=1e-5, atol=1e-6)


BAD_GAZES = [
    ({"horizontal_deg": float("nan")}, "gaze.horizontal_deg"),
    ({"horizontal_deg": 95.0, "vertical_deg": 0.0}, "gaze.horizontal_deg"),
    ({"horizontal_deg": "left"}, "gaze.horizontal_deg"),
    ({"azimuth": 3.0}, "gaze"),
    ({"horizontal_deg": 1.0, "matrix": np.eye(3).tolist()}, "gaze"),
    ({"rotation_vector_deg": [1.0, 2.0]}, "gaze.rotation_vector_deg"),
    ({"matrix": (2 * np.eye(3)).tolist()}, "gaze.matrix"),
    ({"matrix": np.diag([1.0, 1.0, -1.0]).tolist()}, "gaze.matrix"),
    ("primary", "gaze"),
]


@pytest.mark.parametrize("gaze,field", BAD_GAZES)
def test_bad_gaze_raises_typed_error(model, gaze, field):
    with pytest.raises(GazeError) as exc:
        model.moment_matrix(gaze)
    assert exc.value.field == field


def test_bad_gaze_arrays(model):
    with pytest.raises(GazeError, match=r"\(N, 2\)"):
        model.moment_matrix(np.zeros((3, 4)))
    with pytest.raises(GazeError):
        model.moment_matrix([])


def moment_reference(R, I, P, r, lam):
    """The numpy reference of G(gaze) (the formulas of allocator._geometry's module doc, vectorised):
    R (N, 3, 3), I (n, 3) insertions on their wrap spheres, P (n, 3) pulleys, r (n,), λ (n,) →
    (N, 3, n) mm."""
    ins = np.einsum("Nab,nb->Nna", R, I)
    c = np.cross(ins, P[None])
    cn = np.linalg.norm(c, axis=-1)
    wraps = np.einsum("Nna,na->Nn", ins, P) < r * r
    pl = np.linalg.norm(P[None] - ins, axis=-1)
    f = np.where(wraps, r / np.where(cn > 0, cn, 1.0), 1.0 / np.where(pl > 0, pl, 1.0))
    f = np.where(cn > 0, f, 0.0) * lam
    return np.swapaxes(c * f[..., None], 1, 2), wraps


@pytest.mark.parametrize("wrap", ["virtual_globe", "globe"])
@pytest.mark.parametrize("eye", ["right", "left"])
def test_compiled_G_equals_numpy_reference_whatever_was_computed_before(model, wrap, eye):
    """The one production G(gaze) (compiled) against the numpy reference, on a fresh path object and
    on one whose other quantities (insertion, length) were computed first: the same array."""
    from allocator._small import _geometry, moment_columns

    m = (model if eye == "right" else model.mirrored()).with_wrap(wrap)
    rng = np.random.default_rng(7)
    gz = rng.uniform(-50, 50, size=(400, 2))
    R, _ = gaze_rotations(gz, m.eye)
    ref, wraps = moment_reference(R, m.wrap_insertion, m.pulley, m.wrap_radius, m.lam)
    fresh = m.paths(gz)
    G1 = fresh.moment_matrix(m.lam)
    np.testing.assert_allclose(G1, ref, atol=1e-12, rtol=0)
    np.testing.assert_array_equal(fresh.wraps, wraps)
    used = m.paths(gz)
    _ = used.insertion, used.length, used.tangent
    np.testing.assert_array_equal(used.moment_matrix(m.lam), G1)
    np.testing.assert_allclose(used.moment * m.lam[None, :, None], np.swapaxes(ref, 1, 2), atol=1e-12, rtol=0)
    # the one-request path's plain-float copy (kept for its measured speed: _small.moment_columns)
    geo = _geometry(m)
    for k in range(0, 400, 37):
        cols = np.array(moment_columns(geo, tuple(R[k].ravel())))
        np.testing.assert_allclose(cols, G1[k], atol=1e-13, rtol=0)
