"""The wrap registry (allocator/_wraps.py): a wrap mode is one registered WrapGeometry class, and
EyeModel, allocate and the one-request fast path ask that class (issue 20, item 2)."""

from __future__ import annotations

import numpy as np
import pytest

from allocator import EyeModel, ModelError, _small, _wraps, allocate, allocate_batch
from allocator.geometry import gaze_rotations
from allocator.model import (
    WRAP_GEOMETRIES,
    WRAPS,
    WrapGeometry,
    get_wrap,
    register_wrap,
    unregister_wrap,
)


class _StraightPaths:
    """Straight pulley → insertion lines (no wrap): the force acts at the insertion I = R I₀ along
    P − I; moment I × (P − I)/|P − I|, mm."""

    def __init__(self, rotations, origin, insertion, pulley):
        ins = np.einsum("Nij,nj->Nni", rotations, insertion)
        d = pulley[None] - ins
        dist = np.linalg.norm(d, axis=-1)
        self.insertion = self.tangent = ins
        self.direction = d / dist[..., None]
        self.moment = np.cross(ins, self.direction)
        self.wraps = np.zeros(dist.shape, dtype=bool)
        self.length = np.linalg.norm(pulley - origin, axis=-1)[None] + dist
        self.arc = np.zeros(dist.shape)

    def moment_matrix(self, lam):
        return np.swapaxes(self.moment * np.asarray(lam)[None, :, None], 1, 2)


class StraightLine(WrapGeometry):
    """A toy wrap: no sphere at all (radius 0 at the globe centre), straight lines; no plain-float G."""

    name = "straight_line"
    description = "no wrap: straight lines from pulley to insertion (test toy)"

    @classmethod
    def sphere(cls, insertion, globe_radius_mm, wrap_centre, wrap_radius):
        ins = np.asarray(insertion)
        return np.zeros_like(ins, dtype=float), np.zeros(ins.shape[:-1])

    @classmethod
    def paths(cls, model, rotations):
        return _StraightPaths(np.asarray(rotations, dtype=float), model.origin, model.insertion, model.pulley)


class GlobeCopy(_wraps.Globe):
    """The built-in globe under another name: the centred-sphere maths, fast path included."""

    name = "globe_copy"
    description = "the globe wrap under another name (test toy)"


@pytest.fixture
def toy_wraps():
    register_wrap(StraightLine)
    register_wrap(GlobeCopy)
    try:
        yield
    finally:
        unregister_wrap("straight_line")
        unregister_wrap("globe_copy")
    assert tuple(WRAP_GEOMETRIES) == WRAPS


GAZES = [{"horizontal_deg": h, "vertical_deg": v} for h, v in ((0.0, 0.0), (25.0, -10.0), (-30.0, 20.0))]


def test_builtin_registry_is_wraps_in_order():
    assert tuple(WRAP_GEOMETRIES) == WRAPS == ("virtual_globe", "globe", "opensim_sphere")
    assert [get_wrap(w).small_path for w in WRAPS] == [True, True, False]
    assert get_wrap("opensim_sphere").required_muscle_keys == ("wrap_centre_mm", "wrap_radius_mm")
    for w in WRAPS:
        assert get_wrap(w).name == w and get_wrap(w).description


def test_registered_toy_wrap_is_used_by_model_and_allocate(toy_wraps):
    base = EyeModel.named("miller_demer")
    m = base.with_wrap("straight_line")
    assert m.wrap == "straight_line" and m.wrap_geometry is StraightLine
    assert EyeModel.from_dict(m.to_dict()).wrap == "straight_line"
    # G is the toy's, checked muscle by muscle against its definition λᵢ Iᵢ × (Pᵢ − Iᵢ)/|Pᵢ − Iᵢ|.
    G = m.moment_matrix(GAZES)
    R, _ = gaze_rotations(GAZES, m.eye)
    for k in range(len(GAZES)):
        for i in range(m.n_muscles):
            ins = R[k] @ m.insertion[i]
            d = m.pulley[i] - ins
            np.testing.assert_allclose(G[k][:, i], m.lam[i] * np.cross(ins, d / np.linalg.norm(d)), rtol=1e-12,
                                       atol=1e-12)
    assert not np.allclose(G, base.moment_matrix(GAZES))  # the rectus muscles wrap in the built-in modes
    # allocate (one request: no plain-float G for this wrap, so the engine) and a batch use it.
    T = [0.5, -0.3, 1.2]
    one = allocate(T, model=m, gaze=GAZES[1])
    assert one.wrap == "straight_line" and one.status == "optimal"
    np.testing.assert_allclose(G[1] @ one.forces, T, atol=1e-8)
    batch = allocate_batch([T] * 3, model=m, gazes=GAZES)
    assert batch.wrap == "straight_line"
    np.testing.assert_allclose(batch.forces[1], one.forces, atol=1e-12)


def test_small_path_asks_the_registered_class(toy_wraps, monkeypatch):
    calls = []
    real = _small.moment_columns
    monkeypatch.setattr(_small, "moment_columns", lambda geo, R: calls.append(geo.model.wrap) or real(geo, R))
    base = EyeModel.named("miller_demer")
    T, gaze = [0.5, -0.3, 1.2], GAZES[2]
    copy = allocate(T, model=base.with_wrap("globe_copy"), gaze=gaze)
    globe = allocate(T, model=base.with_wrap("globe"), gaze=gaze)
    assert calls == ["globe_copy", "globe"]
    np.testing.assert_array_equal(copy.forces, globe.forces)
    assert copy.wrap == "globe_copy"
    allocate(T, model=base.with_wrap("straight_line"), gaze=gaze)  # small_path False: the batched engine
    assert calls == ["globe_copy", "globe"]


def test_unknown_wrap_lists_the_registered_names(toy_wraps):
    data = EyeModel.named("miller_demer").to_dict()
    data["wrap"] = "cylinder"
    for build in (lambda: EyeModel.from_dict(data), lambda: EyeModel.named("miller_demer", wrap="cylinder"),
                  lambda: EyeModel.named("miller_demer").with_wrap("cylinder")):
        with pytest.raises(ModelError) as exc:
            build()
        assert exc.value.field == "wrap"
        assert exc.value.choices == WRAPS + ("straight_line", "globe_copy")


def test_unregistered_wrap_is_unknown_again():
    register_wrap(StraightLine)
    try:
        data = EyeModel.named("miller_demer").with_wrap("straight_line").to_dict()
    finally:
        unregister_wrap("straight_line")
    with pytest.raises(ModelError) as exc:
        EyeModel.from_dict(data)
    assert exc.value.field == "wrap" and exc.value.choices == WRAPS


def test_required_muscle_keys_come_from_the_class():
    data = EyeModel.named("miller_demer").to_dict()
    data["wrap"] = "opensim_sphere"
    with pytest.raises(ModelError) as exc:
        EyeModel.from_dict(data)
    assert exc.value.field == "muscles.LR.wrap_centre_mm"
    assert "is required with wrap 'opensim_sphere'" in str(exc.value)


def test_register_wrap_checks_the_class():
    with pytest.raises(TypeError):
        register_wrap(object)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="already registered"):
        register_wrap(type("Other", (GlobeCopy,), {"name": "globe"}))
    with pytest.raises(ValueError, match="lowercase identifier"):
        register_wrap(type("Bad", (GlobeCopy,), {"name": "Bad-Name"}))
    with pytest.raises(ValueError, match="description"):
        register_wrap(type("NoDoc", (GlobeCopy,), {"name": "no_doc", "description": " "}))
    assert tuple(WRAP_GEOMETRIES) == WRAPS
