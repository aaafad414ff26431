"""The cost estimate (service/costs.py) on parsed, not yet validated, JSON: monotone in what makes a
request expensive, refusing over the limits with messages naming them, never failing on garbage."""

from __future__ import annotations

import pytest

from service.costs import INLINE_S, OverBudget, estimate
from service.errors import BatchTooLarge

T = [1.0, 0.0, 0.0]


def cost(kind, body, budget=1e9, limit=10**9):
    return estimate(kind, body, batch_limit=limit, budget_s=budget)


def test_a_single_default_allocation_is_solved_inline():
    assert cost("allocate", {"torque": T}).inline
    assert cost("allocate", {"torque": T, "strategy": "pseudo_inverse"}).inline
    assert not cost("allocate", {"torque": T, "strategy": "min_activation", "options": {"method": "milp"}}).inline
    assert cost("allocate", {"torque": T}).seconds <= INLINE_S


def test_the_estimate_grows_with_rows_method_backend_muscles_and_entries():
    rows = [cost("batch", {"torques": [T] * n}).seconds for n in (1, 10, 1000)]
    assert rows == sorted(rows) and rows[0] < rows[-1]
    qp = cost("batch", {"torques": [T] * 100}).seconds
    assert cost("batch", {"torques": [T] * 100, "options": {"backend": "cvxpy"}}).seconds > qp
    enum = cost("batch", {"torques": [T] * 100, "strategy": "min_activation"}).seconds
    milp = cost("batch", {"torques": [T] * 100, "strategy": "min_activation", "options": {"method": "milp"}}).seconds
    assert qp < enum < milp
    big = {"muscles": [{}] * 12}
    assert cost("batch", {"torques": [T] * 100, "strategy": "min_activation", "model": big}).seconds > enum
    one = cost("compare", {"torques": [T] * 4, "strategies": [{"strategy": "pseudo_inverse"}]}).seconds
    three = cost("compare", {"torques": [T] * 4, "strategies": [{"strategy": "pseudo_inverse"}] * 3}).seconds
    assert three > one


def test_over_the_limits_the_errors_name_them():
    with pytest.raises(BatchTooLarge, match="BATCH_LIMIT"):
        cost("batch", {"torques": [["a"]] * 11}, limit=10)
    with pytest.raises(OverBudget, match=r"COST_BUDGET_S.*send at most \d+ rows") as info:
        cost("batch", {"torques": [T] * 100, "strategy": "min_activation", "options": {"method": "milp"}}, budget=1.0)
    assert info.value.error == "over_cost_budget" and info.value.status_code == 422


@pytest.mark.parametrize("body", [None, 3, "x", [], {"torques": {"a": 1}}, {"strategy": ["x"], "options": "y"},
                                  {"strategy": "min_activation", "options": {"method": ["milp"], "all_sets": "yes"}},
                                  {"options": {"backend": {"a": 1}}}, {"model": {"muscles": "abc"}},
                                  {"strategies": "all", "torques": [T]}, {"strategies": [1, None, {"options": 3}]}])
def test_garbage_costs_the_minimum_and_is_left_to_validation(body):
    for kind in ("allocate", "batch", "compare", "hold"):
        c = cost(kind, body)
        assert c.seconds > 0 and c.rows >= 1


def test_every_registered_strategy_and_default_backend_is_priced():
    """The default backend under its current name costs what its former name does, and each strategy of
    the registry has an entry of its own (not the conservative fallback for unknown pairs)."""
    from allocator.formulations import STRATEGIES
    from service.costs import PER_ROW_S

    assert PER_ROW_S[("nonnegative_qp", "dual_newton")] == PER_ROW_S[("nonnegative_qp", "active_set")]
    for name in STRATEGIES:
        assert any(k[0] == name for k in PER_ROW_S), name
