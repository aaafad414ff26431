"""Every bad input raises a typed error whose message names the field (and the choices, if any)."""

import math

import numpy as np
import pytest

import allocator as al
from allocator.problem import parse_strategy_spec
from allocator import (
    GazeError,
    ModelError,
    OptionError,
    TorqueError,
    UnknownBackendError,
    UnknownMuscleError,
    UnknownStrategyError,
)

CASES = [
    # (call kwargs for allocate, error type, field, a word the message must contain)
    (dict(torque=[0, 0, 1], strategy="magic"), UnknownStrategyError, "strategy", "nonnegative_qp"),
    (dict(torque=[0, 0, 1], bogus=1), OptionError, "options.bogus", "upper"),
    (dict(torque=[0, 0, 1], strategy="pseudo_inverse", group="squint"), OptionError, "options.group", "adduction"),
    (dict(torque=[0, 0, 1], strategy="pseudo_inverse", muscles_off=["XX"]), UnknownMuscleError, "options.muscles_off[0]", "LR"),
    (dict(torque=[0, 0, 1], strategy="pseudo_inverse", epsilon={"XX": 1}), UnknownMuscleError, "options.epsilon.XX", "IO"),
    (dict(torque=[0, 0, 1], strategy="pseudo_inverse", epsilon=[1, 2]), OptionError, "options.epsilon", "6"),
    (dict(torque=[0, 0, 1], strategy="pseudo_inverse", A=[[1, 0]]), OptionError, "options.A[0]", "6"),
    (dict(torque=[0, 0, 1], strategy="pseudo_inverse", A=[{"LR": 1}], alpha=[1, 2]), OptionError, "options.alpha", "row"),
    (dict(torque=[0, 0, 1], strategy="pseudo_inverse", alpha=[1]), OptionError, "options.alpha", "without A"),
    (dict(torque=[0, 0, 1], strategy="pseudo_inverse", A=[{"XX": 1}]), UnknownMuscleError, "options.A[0].XX", "SO"),
    (dict(torque=[0, 0, 1], strategy="pseudo_inverse", redistribute="maybe"), OptionError, "options.redistribute", "true"),
    (dict(torque=[0, 0, 1], backend="gurobi"), UnknownBackendError, "options.backend", "daqp"),
    (dict(torque=[0, 0, 1], weights={"LR": 0}), OptionError, "options.weights.LR", "≥ 1e-06"),
    (dict(torque=[0, 0, 1], weights={"LR": math.nan}), OptionError, "options.weights.LR", "finite"),
    (dict(torque=[0, 0, 1], lower=-0.1), OptionError, "options.lower", "≥ 0"),
    (dict(torque=[0, 0, 1], lower={"IO": -0.1}), OptionError, "options.lower.IO", "≥ 0"),
    (dict(torque=[0, 0, 1], lower={"SO": 1.0}, upper={"SO": 0.5}), OptionError, "options.lower.SO", "exceeds"),
    (dict(torque=[0, 0, 1], upper="high"), OptionError, "options.upper", "number"),
    (dict(torque=[0, 0, 1], axis_weights={"w": 1}), OptionError, "options.axis_weights.w", "x"),
    (dict(torque=[0, 0, 1], axis_weights=[1, 2]), OptionError, "options.axis_weights", "three"),
    (dict(torque=[0, 0, 1], tolerance=0), OptionError, "options.tolerance", "≥ 1e-12"),
    (dict(torque=[0, 0, 1], upper={"SR": 150.0}), OptionError, "options.upper.SR", "≤ 100"),
    (dict(torque=[0, 0, 1], strategy="pseudo_inverse", A=[{"LR": 1}], alpha=[500]), OptionError, "options.alpha[0]", "≤ 100"),
    (dict(torque=[0, 0, 1], strategy="min_activation", method="guess"), OptionError, "options.method", "milp"),
    (dict(torque=[0, 0, 1], strategy="min_activation", all_sets=3), OptionError, "options.all_sets", "true"),
    (dict(torque=[0, 0]), TorqueError, "torque", "shape"),
    (dict(torque=[0, 0, math.nan]), TorqueError, "torque[0]", "finite"),
    (dict(torque=[0, 0, math.inf]), TorqueError, "torque[0]", "finite"),
    (dict(torque="up"), TorqueError, "torque", "numbers"),
    (dict(torque=[[0, 0, 1], [0, 0, 2]]), TorqueError, "torque", "allocate_batch"),
    (dict(torque=[0, 0, 1], gaze={"horizontal_deg": 120}), GazeError, "gaze.horizontal_deg", "±"),
    (dict(torque=[0, 0, 1], model="orbit-3000"), ModelError, "model", "miller_demer"),
    (dict(torque=[0, 0, 1], eye="cyclops"), ModelError, "eye", "left"),
]


@pytest.mark.parametrize("kwargs,err,field,word", CASES, ids=[f"{c[1].__name__}:{c[2]}" for c in CASES])
def test_bad_input_raises_typed_error(kwargs, err, field, word):
    kw = dict(kwargs)
    torque = kw.pop("torque")
    with pytest.raises(err) as exc:
        al.allocate(torque, **kw)
    assert exc.value.field == field, exc.value.message
    assert str(exc.value).startswith(field)
    assert word in str(exc.value)
    assert isinstance(exc.value, al.AllocatorError) and isinstance(exc.value, ValueError)


def test_batch_errors():
    with pytest.raises(TorqueError, match="empty"):
        al.allocate_batch(np.zeros((0, 3)))
    with pytest.raises(TorqueError, match="shape"):
        al.allocate_batch(np.zeros((4, 2)))
    with pytest.raises(TorqueError, match=r"torques\[2\]"):
        al.allocate_batch([[0, 0, 1], [0, 0, 1], [0, math.nan, 0]])
    with pytest.raises(GazeError, match="3 entries for 2 torques"):
        al.allocate_batch(np.zeros((2, 3)), gazes=np.zeros((3, 2)))
    with pytest.raises(GazeError, match=r"gazes\[1\]"):
        al.allocate_batch(np.zeros((2, 3)), gazes=[{"horizontal_deg": 0}, {"vertical": 1}])


def test_strategy_spec_parsing():
    assert parse_strategy_spec("nonnegative_qp") == ("nonnegative_qp", {})
    assert parse_strategy_spec("nonnegative_qp:backend=osqp") == ("nonnegative_qp", {"backend": "osqp"})
    name, opts = parse_strategy_spec('pseudo_inverse:muscles_off=SO,IR,redistribute=true,epsilon={"LR":0.1}')
    assert name == "pseudo_inverse"
    assert opts == {"muscles_off": ["SO", "IR"], "redistribute": True, "epsilon": {"LR": 0.1}}
    assert parse_strategy_spec("nonnegative_qp:upper=1.2,weights=[1,1,1,1,2,2]")[1] == {
        "upper": 1.2, "weights": [1, 1, 1, 1, 2, 2]}
    with pytest.raises(OptionError, match="key=value"):
        parse_strategy_spec("nonnegative_qp:osqp")
    with pytest.raises(OptionError):
        parse_strategy_spec("")
