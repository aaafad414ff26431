"""Physiology inputs outside plausible ranges are refused with the range; states far from physiology
are flagged (issue 13)."""

from __future__ import annotations

import pytest

from allocator import EyeModel, ModelError, hold
from allocator.dynamics.physiology import FIBER_LENGTH_NORM_RANGE, FIBER_LENGTH_RANGE_MM, TENDON_SLACK_RANGE_MM


def _model(**changes):
    d = EyeModel.default().to_dict()
    for m in d["muscles"]:
        m.update(changes)
    return EyeModel.from_dict({**d, "name": "changed"})


@pytest.mark.parametrize("key,value", [("optimal_fiber_length_mm", 0.1), ("optimal_fiber_length_mm", 5.0),
                                       ("optimal_fiber_length_mm", 500.0), ("tendon_slack_length_mm", 90.0)])
def test_implausible_lengths_are_refused_naming_field_and_range(key, value):
    with pytest.raises(ModelError) as e:
        hold({"horizontal_deg": 20.0, "vertical_deg": 0.0}, model=_model(**{key: value}))
    lo, hi = FIBER_LENGTH_RANGE_MM if key.startswith("optimal") else TENDON_SLACK_RANGE_MM
    assert e.value.field == f"muscles.LR.{key}"
    assert f"{lo:g}–{hi:g} mm" in str(e.value) and "Filip" in str(e.value)


def test_without_physiology_the_lengths_are_not_used():
    r = hold({"horizontal_deg": 20.0, "vertical_deg": 0.0}, model=_model(optimal_fiber_length_mm=0.1),
             physiology=False)
    assert r.status == "optimal" and r.physiology_flags == []


def test_states_outside_the_fitted_range_are_flagged_not_hidden():
    ok = hold({"horizontal_deg": 20.0, "vertical_deg": 0.0})
    assert ok.physiology_flags == [] and ok.to_dict()["physiology_flags"] == []
    # Short (but admitted) fibres: a 45° abduction stretches the MR far past the curves' range.
    short = hold({"horizontal_deg": -45.0, "vertical_deg": 0.0}, model=_model(optimal_fiber_length_mm=10.0))
    lo, hi = FIBER_LENGTH_NORM_RANGE
    out = {m for m, v in zip(short.muscles, short.fiber_length_norm) if not lo <= v <= hi}
    assert out and {f.split(":")[0] for f in short.physiology_flags} == out
    assert all("extrapolated" in f for f in short.physiology_flags)
