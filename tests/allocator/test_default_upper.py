"""The default upper force bound comes from the model (its reference muscle's maximum force)."""

import numpy as np
import pytest

import allocator
from allocator import EyeModel
from allocator.dynamics import allocate_with_physiology


def _scaled(factor: float, *, drop_reference: bool = False) -> EyeModel:
    """The default geometry with every maximum force × factor (λ unchanged), as a custom model."""
    d = EyeModel.default().to_dict()
    d["name"], d["muscle_set"] = f"strong_{factor:g}", "custom"
    for m in d["muscles"]:
        m["max_force_N"] *= factor
    if drop_reference:  # no muscle with λ = 1: the first muscle's F_max/λ is the unit
        d["muscles"] = [m for m in d["muscles"] if m["name"] != "LR"]
    return EyeModel.from_dict(d)


@pytest.mark.parametrize("name", allocator.bundled_models())
def test_bundled_models_reference_is_the_lr(name):
    m = EyeModel.named(name)
    lr = m.index("LR")
    assert m.reference_muscle == "LR" and m.lam[lr] == 1.0
    assert m.reference_max_force == m.max_force[lr] == pytest.approx(1.471)


def test_custom_reference_force_without_a_unit_lambda():
    m = _scaled(2.0, drop_reference=True)
    assert m.reference_muscle == m.muscles[0] == "MR"
    assert m.reference_max_force == pytest.approx(m.max_force[0] / m.lam[0]) == pytest.approx(2 * 1.574 / 1.07)


@pytest.mark.parametrize("strategy", ["nonnegative_qp", "min_activation", "pseudo_inverse"])
def test_every_strategy_defaults_to_the_models_reference_force(strategy):
    for m in (EyeModel.default(), EyeModel.named("volkmann"), _scaled(2.0)):
        r = allocator.allocate([1.0, 0.0, 0.5], strategy=strategy, model=m)
        assert np.allclose(r.upper, m.reference_max_force), (strategy, m.name)
        assert r.upper_source.startswith(f"model {m.name!r} reference muscle LR max_force_N")
        assert str(m.reference_max_force)[:5] in r.upper_source
        d = r.to_dict()
        assert d["upper"] == dict(zip(m.muscles, r.upper.tolist())) and d["upper_source"] == r.upper_source


def test_stronger_model_reaches_a_torque_the_default_cannot():
    """The bound is not a constant: at twice the forces, a torque beyond the default set is attainable."""
    T = [0.0, 0.0, 30.0]  # adduction beyond the ~22 N·mm that 1.471 N per muscle produce at primary position
    weak = allocator.allocate(T, model=EyeModel.default())
    strong = allocator.allocate(T, model=_scaled(2.0))
    assert weak.status == "unattainable" and weak.forces.max() == pytest.approx(1.471)
    assert strong.status == "optimal" and strong.residual_norm < 1e-9
    assert strong.forces.max() > 1.471 + 1e-6 and np.all(strong.forces <= 2 * 1.471 + 1e-9)


def test_user_upper_is_reported_as_the_source():
    r = allocator.allocate([1.0, 0.0, 0.0], upper=1.0)
    assert np.allclose(r.upper, 1.0) and r.upper_source == "options.upper"
    r = allocator.allocate([1.0, 0.0, 0.0], upper={"SO": 0.5})
    assert r.upper[r.muscles.index("SO")] == 0.5 and r.upper[0] == pytest.approx(1.471)
    assert r.upper_source.startswith("options.upper for SO; the others model 'miller_demer'")


def test_option_listing_states_the_model_default():
    for s in allocator.strategies():
        upper = next(o for o in s["options"] if o["name"] == "upper")
        assert upper["default"] is None
        if s["name"] == "recruitment":
            # Bounds on activation: the default is each muscle's own maximum (from its max_force_N).
            assert "own maximum" in upper["doc"] and upper["unit"].startswith("activation")
            continue
        assert upper["unit"] == "N"
        assert "reference maximum force" in upper["doc"] and "reference_max_force" in upper["doc"]


def test_attainable_set_and_physiology_use_the_model_default():
    m = _scaled(2.0)
    assert np.allclose(allocator.attainable_set(m).upper, m.reference_max_force)
    a = allocate_with_physiology([0.0, 0.0, 1.0], model=m, physiology=False)
    assert np.allclose(a.upper, m.reference_max_force) and a.upper_source.startswith("model 'strong_2'")
    p = allocate_with_physiology([0.0, 0.0, 1.0], model=m, physiology=True)
    assert p.upper_source.startswith("min(model 'strong_2'") and np.all(p.upper <= m.reference_max_force + 1e-12)
