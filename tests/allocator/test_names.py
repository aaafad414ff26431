"""One meaning per name (issue 20 item 6): a backend name of the project's own engines belongs to one
strategy (third-party package names, such as ``cvxpy``, name that package wherever they appear), and
the two torque limits — the library's floating-point one and the HTTP API's accepted range — have
names that say which is which."""

from __future__ import annotations

import allocator
from allocator.formulations import STRATEGIES

THIRD_PARTY = {"clarabel", "osqp", "daqp", "quadprog", "cvxpy"}


def _backend_choices() -> dict[str, set[str]]:
    out = {}
    for d in allocator.strategies():
        for o in d["options"]:
            if o["name"] == "backend":
                out[d["name"]] = set(o["choices"])
    return out


def test_own_backend_names_belong_to_one_strategy():
    choices = _backend_choices()
    assert set(choices) >= {"nonnegative_qp", "recruitment"}
    seen: dict[str, str] = {}
    for strategy, names in choices.items():
        for b in names - THIRD_PARTY:
            assert b not in seen, f"backend {b!r} means something for both {seen[b]} and {strategy}"
            seen[b] = strategy
    # The former name of the QP engine stays an alias of that engine, and only there.
    assert "active_set" in choices["nonnegative_qp"] and "active_set" not in choices["recruitment"]


def test_recruitment_refuses_the_qp_alias_with_its_choices():
    import pytest

    with pytest.raises(allocator.UnknownBackendError) as e:
        allocator.allocate([0.0, 0.0, 1.0], strategy="recruitment", backend="active_set")
    assert e.value.field == "options.backend" and "exact" in e.value.choices
    r = allocator.allocate([0.0, 0.0, 1.0], strategy="recruitment")
    assert r.backend.startswith("exact:")


def test_backend_choices_are_what_each_strategy_declares():
    for name, names in _backend_choices().items():
        declared = next(s for s in STRATEGIES[name].options_spec if s.name == "backend")
        assert names <= set(declared.choices), name


def test_the_two_torque_limits_have_distinct_names():
    from allocator import _problem
    from service.schemas import common

    assert _problem.FLOAT_TORQUE_LIMIT_NMM == 1e12
    assert common.REQUEST_TORQUE_LIMIT_NMM == 1000.0
    assert not hasattr(_problem, "TORQUE_LIMIT_NMM") and not hasattr(common, "TORQUE_LIMIT_NMM")
