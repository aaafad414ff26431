"""Eye model: bundled data, validation errors naming muscle and field, mirroring, round trips."""

import copy
import json
import math

import numpy as np
import pytest

from allocator import EyeModel, ModelError, UnknownMuscleError, bundled_models
from allocator.model import HUMAN_MUSCLES


def test_bundled_sets_and_default(model):
    assert set(bundled_models()) == {"miller_demer", "volkmann", "upat"}  # upat: issue 15
    assert model.name == "miller_demer"
    assert model.muscles == HUMAN_MUSCLES
    assert model.globe_radius_mm == 11.99 and model.globe_mass_g == 7.5
    np.testing.assert_allclose(model.lam, [1.00, 1.07, 0.80, 0.97, 0.41, 0.38])
    # λ equals max force relative to the LR's (docs/model-and-frame.md), to the paper's two decimals.
    np.testing.assert_allclose(model.max_force / model.max_force[0], model.lam, atol=0.005)
    assert all("SEE++" in model.sources["geometry"] or "Miller" in model.sources["geometry"] for _ in [0])
    v = EyeModel.named("volkmann")
    assert v.globe_radius_mm == 12.43 and not any(v.has_pulley)


def test_signed_table2_values(model):
    i = model.index
    np.testing.assert_array_equal(model.origin[i("LR")], [-13.0, -34.0, -1.0])
    np.testing.assert_array_equal(model.insertion[i("SR")], [2.76, 6.46, 10.25])
    np.testing.assert_array_equal(model.pulley[i("SO")], [-15.27, 11.0, 11.75])
    assert not model.has_pulley[i("IO")]
    np.testing.assert_array_equal(model.pulley[i("IO")], model.origin[i("IO")])


def test_round_trip_and_file(model, tmp_path):
    d = model.to_dict()
    again = EyeModel.from_dict(d)
    assert again.content_hash == model.content_hash
    p = tmp_path / "m.json"
    p.write_text(json.dumps(d))
    assert EyeModel.from_file(p).content_hash == model.content_hash
    np.testing.assert_array_equal(EyeModel.from_file(p).moment_matrix(), model.moment_matrix())


def test_mirrored_left_eye(model):
    left = model.mirrored()
    assert left.eye == "left"
    np.testing.assert_array_equal(left.origin[:, 0], -model.origin[:, 0])
    np.testing.assert_array_equal(left.insertion[:, 1:], model.insertion[:, 1:])
    # Moments are pseudo-vectors: mirroring x keeps their x component and flips y and z.
    np.testing.assert_allclose(left.moment_matrix(), np.diag([1.0, -1.0, -1.0]) @ model.moment_matrix(), atol=1e-12)
    assert left.mirrored().content_hash == model.content_hash
    assert EyeModel.named("miller_demer", eye="left").content_hash == left.content_hash
    # Anatomical naming: MR adducts both eyes.
    for m in (model, left):
        assert m.anatomical_components(m.moment_matrix()[:, m.index("MR")])["adduction"] > 0


def _base():
    return EyeModel.default().to_dict()


def _muscle(d, name):
    return next(m for m in d["muscles"] if m["name"] == name)


def _drop_muscle(d):
    d["muscles"] = [m for m in d["muscles"] if m["name"] != "SO"]


def _extra_muscle(d):
    m = copy.deepcopy(_muscle(d, "LR"))
    m["name"] = "XR"
    d["muscles"].append(m)


BAD_MODELS = [
    ("missing muscle", _drop_muscle, "muscles.SO"),
    ("extra muscle", _extra_muscle, "muscles.XR"),
    ("duplicate muscle", lambda d: d["muscles"].append(copy.deepcopy(_muscle(d, "MR"))), "muscles.MR"),
    ("NaN coordinate", lambda d: _muscle(d, "SR")["insertion_mm"].__setitem__(0, math.nan), "muscles.SR.insertion_mm"),
    ("infinite lambda", lambda d: _muscle(d, "IR").__setitem__("lambda", math.inf), "muscles.IR.lambda"),
    ("string coordinate", lambda d: _muscle(d, "LR")["origin_mm"].__setitem__(1, "x"), "muscles.LR.origin_mm"),
    ("two coordinates", lambda d: _muscle(d, "LR").__setitem__("origin_mm", [1.0, 2.0]), "muscles.LR.origin_mm"),
    ("pulley inside the globe", lambda d: _muscle(d, "SO").__setitem__("pulley_mm", [1.0, 2.0, 3.0]), "muscles.SO.pulley_mm"),
    ("pulley on the origin", lambda d: _muscle(d, "MR").__setitem__("pulley_mm", list(_muscle(d, "MR")["origin_mm"])), "muscles.MR.pulley_mm"),
    ("pulley on the insertion", lambda d: _muscle(d, "MR").__setitem__("pulley_mm", [-9.65, 8.84, 0.0]), "muscles.MR.pulley_mm"),
    ("insertion inside the globe", lambda d: _muscle(d, "LR").__setitem__("insertion_mm", [5.0, 3.0, 0.0]), "muscles.LR.insertion_mm"),
    ("zero-length lever (centre, insertion, pulley collinear)",
     lambda d: _muscle(d, "LR").__setitem__("pulley_mm", [20.16, 13.0, 0.0]), "muscles.LR.insertion_mm"),
    ("negative max force", lambda d: _muscle(d, "IO").__setitem__("max_force_N", -1.0), "muscles.IO.max_force_N"),
    ("unknown muscle field", lambda d: _muscle(d, "IO").__setitem__("colour", "red"), "muscles.IO.colour"),
    ("missing insertion", lambda d: _muscle(d, "IO").pop("insertion_mm"), "muscles.IO.insertion_mm"),
    ("unknown top-level field", lambda d: d.__setitem__("extra", 1), "extra"),
    ("bad globe", lambda d: d.__setitem__("globe", {"mass_g": 7.5}), "globe"),
    ("zero radius", lambda d: d["globe"].__setitem__("radius_mm", 0), "globe.radius_mm"),
    ("unknown eye", lambda d: d.__setitem__("eye", "middle"), "eye"),
    ("unknown wrap", lambda d: d.__setitem__("wrap", "cylinder"), "wrap"),
]


@pytest.mark.parametrize("what,mutate,field", BAD_MODELS, ids=[b[0] for b in BAD_MODELS])
def test_invalid_models_raise_typed_error_naming_field(what, mutate, field):
    d = _base()
    mutate(d)
    with pytest.raises(ModelError) as exc:
        EyeModel.from_dict(d)
    assert exc.value.field == field, exc.value.message
    assert field in str(exc.value)


def test_custom_muscle_set_allowed_when_declared():
    d = _base()
    _extra_muscle(d)
    d["muscle_set"] = "custom"
    m = EyeModel.from_dict(d)
    assert m.n_muscles == 7 and m.moment_matrix().shape == (3, 7)


def test_unknown_names_list_choices(tmp_path):
    with pytest.raises(ModelError) as exc:
        EyeModel.named("nope")
    assert exc.value.choices == ("miller_demer", "upat", "volkmann")  # upat: issue 15
    with pytest.raises(UnknownMuscleError) as exc2:
        EyeModel.default().index("XX")
    assert "LR" in str(exc2.value)
    with pytest.raises(ModelError, match="path"):
        EyeModel.from_file(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ModelError, match="not valid JSON"):
        EyeModel.from_file(tmp_path / "bad.json")


def test_globe_wrap_projects_insertions(model):
    g = model.with_wrap("globe")
    np.testing.assert_allclose(np.linalg.norm(g.wrap_insertion, axis=1), 11.99)
    Gv, Gg = model.moment_matrix(), g.moment_matrix()
    # Same moment directions, shorter (or equal) lever arms: MR by about 8 %.
    cos = np.sum(Gv * Gg, axis=0) / np.linalg.norm(Gv, axis=0) / np.linalg.norm(Gg, axis=0)
    np.testing.assert_allclose(cos, 1.0, atol=2e-3)
    ratio = np.linalg.norm(Gg, axis=0) / np.linalg.norm(Gv, axis=0)
    assert np.all(ratio <= 1 + 1e-12)
    assert ratio[model.index("MR")] == pytest.approx(11.99 / 13.09, rel=0.02)


def test_inertia(model):
    assert model.inertia_kg_mm2 == pytest.approx(0.4 * 7.5e-3 * 11.99**2)
