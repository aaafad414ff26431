"""Option specifications (the registry's source of truth for every consumer) and the error attributes."""

from __future__ import annotations

import inspect

import pytest

import allocator
from allocator import _errors
from allocator.formulations import KINDS, STRATEGIES, TOLERANCE_SPEC, OptionSpec, make_strategy
from allocator.solvers import ALIASES


@pytest.mark.parametrize("name", list(STRATEGIES))
def test_every_option_is_fully_specified_and_its_default_is_valid(name):
    cls = STRATEGIES[name]
    assert any(s is TOLERANCE_SPEC for s in cls.options_spec)
    for s in cls.options_spec:
        assert s.kind in KINDS and s.doc.strip(), s.name
        if s.kind == "choice":
            assert s.choices and (s.default in s.choices or (s.nullable and s.default is None)), s.name
        if s.default is not None:
            s.check(f"options.{s.name}", s.default)  # the default lies within its own limits
        if s.numeric and s.kind not in ("muscles",):
            assert s.limits(), f"{name}.{s.name}: a numeric option needs limits"
    make_strategy(name, {s.name: s.default for s in cls.options_spec if s.default is not None})


def test_kind_is_inferred_for_the_obvious_cases_and_checked():
    assert OptionSpec("c", "string", "a", "A choice.", choices=("a", "b")).kind == "choice"
    assert OptionSpec("b", "bool", False, "A switch.").kind == "bool"
    assert OptionSpec("p", "float", 2.0, "An exponent.", gt=1.0, le=10.0).kind == "number"
    with pytest.raises(ValueError, match="set kind"):
        OptionSpec("m", "list of muscle names", [], "Muscles.")
    with pytest.raises(ValueError, match="kind"):
        OptionSpec("x", "string", "a", "d", kind="colour")
    with pytest.raises(ValueError, match="choices"):
        OptionSpec("x", "float", 1.0, "d", kind="number", choices=("a",))


def test_check_names_the_field_of_each_number():
    spec = OptionSpec("upper", "per muscle", 1.0, "Upper bound.", "N", kind="per_muscle", gt=0.0, le=100.0)
    assert spec.range_text() == "0 < value ≤ 100"
    spec.check("options.upper", {"SR": 1.0, "LR": 100.0})
    with pytest.raises(allocator.OptionError) as exc:
        spec.check("options.upper", {"SR": 1.0, "LR": 100.5})
    assert (exc.value.field, exc.value.reason) == ("options.upper.LR", "must be ≤ 100, got 100.5")
    with pytest.raises(allocator.OptionError, match=r"options\.upper: must be > 0, got 0"):
        spec.check("options.upper", 0)
    rows = OptionSpec("A", "rows", None, "Rows.", kind="muscle_rows", ge=-1.0, le=1.0, nullable=True)
    with pytest.raises(allocator.OptionError) as exc:
        rows.check("options.A", [{"LR": 0.5}, {"SO": -2}])
    assert exc.value.field == "options.A[1].SO"
    spec.check("options.upper", "high")  # types are the parser's job (it names the same field)


def test_strategies_publish_limits_and_the_library_enforces_them():
    listed = {s["name"]: {o["name"]: o for o in s["options"]} for s in allocator.strategies()}
    assert listed["nonnegative_qp"]["upper"]["le"] == 100.0 and listed["nonnegative_qp"]["lower"]["ge"] == 0.0
    # The installed backends, then the accepted former names (aliases).
    assert listed["nonnegative_qp"]["backend"]["choices"] == list(allocator.backends()) + list(ALIASES)
    with pytest.raises(allocator.OptionError, match=r"options\.weights\.SO: must be ≤ 1e\+06"):
        allocator.allocate([0, 0, 1], weights={"SO": 2e6})


def test_errors_keep_field_reason_and_choices_apart():
    exc = allocator.UnknownStrategyError("strategy", "unknown strategy 'magic'", choices=("a", "b"))
    assert (exc.field, exc.reason, exc.choices) == ("strategy", "unknown strategy 'magic'", ("a", "b"))
    assert exc.message == str(exc) == "strategy: unknown strategy 'magic' (valid choices: a, b)"
    moved = exc.renamed("body.strategy")
    assert type(moved) is allocator.UnknownStrategyError
    assert (moved.field, moved.reason, moved.choices) == ("body.strategy", exc.reason, exc.choices)
    with pytest.raises(allocator.OptionError) as caught:
        allocator.allocate([0, 0, 1], strategy="min_activation", method="guess")
    assert caught.value.reason == "unknown value 'guess'" and caught.value.choices == ("auto", "enumerate", "milp")


def test_the_exception_tree_docstring_draws_every_error():
    doc = inspect.getdoc(_errors)
    classes = [c for _, c in inspect.getmembers(_errors, inspect.isclass) if issubclass(c, allocator.AllocatorError)]
    assert len(classes) == 9
    for c in classes:
        assert c.__name__ in doc
        assert getattr(allocator, c.__name__) is c  # every error is public
    assert not hasattr(allocator, "SolverError")  # never raised, so removed
