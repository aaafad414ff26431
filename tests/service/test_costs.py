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
        assert c.seconds > 0 and c.peak_bytes > 0 and c.rows >= 1


def test_every_registered_strategy_declares_its_own_cost():
    """Each strategy of the registry prices itself (not the base class's conservative default), and the
    default backend under its former name costs what it does under its current one."""
    from allocator.formulations import STRATEGIES, Strategy, make_strategy

    for name, cls in STRATEGIES.items():
        assert cls.cost is not Strategy.cost, name
        c = cls().cost(100, 6)
        assert c.cpu_s > 0 and c.peak_bytes > 0, name
    assert make_strategy("nonnegative_qp", {"backend": "active_set"}).cost(10, 6) == \
        make_strategy("nonnegative_qp", {"backend": "dual_newton"}).cost(10, 6)


def test_the_service_names_no_strategy():
    """The gate, the solve runner and the routing read the declarations; none spells a strategy's name."""
    from pathlib import Path

    from allocator.formulations import STRATEGIES

    root = Path(__file__).resolve().parents[2] / "service"
    for f in ("costs.py", "dependencies.py", "routing.py", "solver_pool.py"):
        text = (root / f).read_text()
        for name in STRATEGIES:
            assert f'"{name}"' not in text and f"'{name}'" not in text, (f, name)


def inline(n):
    return {"muscles": [{}] * n}


def test_combinatorial_methods_are_priced_by_their_growth():
    """min_activation's support enumeration (2ⁿ supports) grows exponentially with the muscle count;
    recruitment's linear / min_max enumerate vertices up to six muscles and go to HiGHS per row beyond
    (3–6 ms CPU, 9–11 ms wall per row measured under load for 7–16 muscles, under 1 MB), so issue 21's
    measured cases — 2 rows of linear on 16 muscles took 18 s and 1.4 GB by enumeration — are priced as
    what runs now: at least the measured wall time per row, never on the event loop."""
    six = cost("allocate", {"torque": T, "strategy": "min_activation"})
    nine = cost("allocate", {"torque": T, "strategy": "min_activation", "model": inline(9)})
    assert six.inline and not nine.inline and nine.seconds > 100 * six.seconds
    for criterion in ("min_max", "linear"):
        enum6 = cost("batch", {"torques": [T] * 2, "strategy": "recruitment", "options": {"criterion": criterion}})
        highs = [cost("batch", {"torques": [T] * rows, "strategy": "recruitment", "options": {"criterion": criterion},
                                "model": inline(n)}) for n in (8, 12, 16) for rows in (2, 20)]
        assert not enum6.inline and all(not h.inline for h in highs)
        for two, twenty in zip(highs[::2], highs[1::2]):
            assert two.seconds >= 2 * 0.011 and twenty.seconds >= 20 * 0.011  # at least the measured per-row time
            assert twenty.seconds > 5 * two.seconds  # per row: linear in rows
            assert two.peak_bytes < 64 << 20


def test_the_memory_budget_refuses_with_the_limit_named():
    # min_max's vertex enumeration keeps every candidate of a chunk of rows until the tie-break.
    body = {"torques": [T] * 100_000, "strategy": "recruitment", "options": {"criterion": "min_max"}}
    with pytest.raises(OverBudget, match=r"MiB of memory.*MEMORY_BUDGET_BYTES") as info:
        estimate("batch", body, batch_limit=10**9, budget_s=1e9, memory_budget_bytes=512 << 20)
    assert info.value.status_code == 422
    many = {"torques": [T] * 200_000, "strategy": "pseudo_inverse"}
    with pytest.raises(OverBudget, match=r"send at most \d+ rows") as info:
        estimate("batch", many, batch_limit=10**9, budget_s=1e9, memory_budget_bytes=64 << 20)
    fit = int(info.value.message.split("send at most ")[1].split()[0])
    assert 0 < fit < 200_000
    estimate("batch", {**many, "torques": [T] * fit}, batch_limit=10**9, budget_s=1e9, memory_budget_bytes=64 << 20)


def test_high_exponent_recruitment_compare_is_not_inline():
    """Issue 21: eight recruitment entries with p ≈ 10 were priced at 3 ms and stalled the loop."""
    entries = [{"strategy": "recruitment", "options": {"p": 10 - k / 100}} for k in range(8)]
    assert not cost("compare", {"torques": [T], "strategies": entries}).inline
    assert not cost("allocate", {"torque": T, "strategy": "recruitment", "options": {"p": 10}}).inline


def test_a_plug_in_strategy_is_priced_by_its_own_declaration():
    from allocator.formulations import Cost, register_strategy, unregister_strategy

    from .toy_strategy import ToyMinNorm

    class Priced(ToyMinNorm):
        name = "toy_priced"

        def cost(self, n_rows, n_muscles):
            return Cost(0.5 * n_rows, 1000 * n_rows)

    generic = cost("batch", {"torques": [T] * 10, "strategy": "toy_min_norm"})  # unknown here: the base default
    register_strategy(Priced)
    try:
        c = cost("batch", {"torques": [T] * 10, "strategy": "toy_priced"})
        assert c.seconds == pytest.approx(5.0, rel=0.01) and not c.inline
        with pytest.raises(OverBudget, match="send at most 3 rows"):
            cost("batch", {"torques": [T] * 10, "strategy": "toy_priced"}, budget=2.0)
    finally:
        unregister_strategy("toy_priced")
    assert generic.seconds > 0 and not generic.inline


def _sequence(n, horizon):
    return {"torques": [T] * n, "dt_s": 1e-3, "horizon": horizon,
            "temporal": {"smoothing": 1.0, "rate_limit_N_per_s": 25.0, "activation_ms": "upat"}}


def test_a_whole_horizon_sequence_is_priced_at_least_as_measured_and_bounded_in_memory():
    """The whole horizon is one sparse QP: measured (allocator/temporal/_cost.py) 5.0 ms CPU per step and
    6.3 kB per step and muscle for the 10 000-step saccade, 3.0 ms and 6.4 kB at 2 000 steps. Its price
    covers that, never runs on the event loop, and the memory budget refuses it with the limit named."""
    for n, per_step_s in ((2000, 3.0e-3), (10_000, 5.0e-3)):
        whole = cost("sequence", _sequence(n, "whole"))
        assert not whole.inline
        assert whole.seconds >= n * per_step_s and whole.peak_bytes >= n * 6 * 6400
        assert whole.seconds > cost("sequence", _sequence(n, "causal")).seconds
    with pytest.raises(OverBudget, match=r"MiB of memory.*MEMORY_BUDGET_BYTES.*send at most \d+ rows"):
        estimate("sequence", _sequence(20_000, "whole"), batch_limit=10**9, budget_s=1e9,
                 memory_budget_bytes=256 << 20)
    with pytest.raises(OverBudget, match=r"COST_BUDGET_S.*send at most \d+ rows"):
        estimate("sequence", _sequence(20_000, "whole"), batch_limit=10**9, budget_s=30.0)
