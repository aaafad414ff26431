"""Strategy specifications for a comparison: ``"name"`` or ``"name:key=value,..."`` with options."""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from .._api import parse_strategy_spec
from .._errors import AllocatorError, OptionError
from .._model import EyeModel
from ..formulations import make_strategy

__all__ = ["StrategySpec", "parse_strategies", "format_strategy_spec", "default_strategies"]


def default_strategies() -> tuple[str, ...]:
    """The strategies compared when none are named: every registered strategy with default options, in
    registry order (so a strategy registered at run time is compared too) — the default of
    :func:`allocator.compare`, ``eye-alloc compare`` and ``POST /v1/compare`` alike."""
    from ..formulations import STRATEGIES

    return tuple(STRATEGIES)


@dataclass(frozen=True)
class StrategySpec:
    """One compared strategy: ``label`` (the spec text, unique in a comparison), ``name`` and ``options``."""

    label: str
    name: str
    options: dict[str, Any]

    @property
    def options_json(self) -> str:
        return json.dumps(self.options, sort_keys=True, separators=(",", ":"))

    def to_dict(self) -> dict[str, Any]:
        return {"label": self.label, "name": self.name, "options": self.options}


_BARE = re.compile(r"^[A-Za-z_][A-Za-z0-9_.-]*$")


def _value_text(v: Any) -> str:
    # Plain words stay bare (group=depression); everything else is JSON, which the parser reads first.
    if isinstance(v, str) and _BARE.match(v) and v.lower() not in ("true", "false", "null", "nan", "infinity"):
        return v
    return json.dumps(v, separators=(",", ":"))


def format_strategy_spec(name: str, options: Mapping[str, Any]) -> str:
    """The spec text that :func:`allocator.problem.parse_strategy_spec` parses back to ``(name, options)``."""
    if not options:
        return name
    return name + ":" + ",".join(f"{k}={_value_text(v)}" for k, v in options.items())


def _one(item: Any, field: str) -> StrategySpec:
    if isinstance(item, StrategySpec):
        return item
    if isinstance(item, str):
        name, options = parse_strategy_spec(item)
        return StrategySpec(item.strip(), name, options)
    if isinstance(item, Mapping) and "name" in item:
        opts = dict(item.get("options") or {})
        return StrategySpec(str(item.get("label") or format_strategy_spec(item["name"], opts)), item["name"], opts)
    if isinstance(item, Sequence) and len(item) == 2 and isinstance(item[0], str) and isinstance(item[1], Mapping):
        return StrategySpec(format_strategy_spec(item[0], item[1]), item[0], dict(item[1]))
    raise OptionError(field, "must be a spec string such as 'nonnegative_qp:backend=osqp', a (name, options) pair "
                             "or a {name, options} mapping")


def parse_strategies(items: Any, model: EyeModel | None = None) -> tuple[StrategySpec, ...]:
    """Parse and, when ``model`` is given, validate every spec (unknown strategies or options raise
    before anything runs). Labels must be unique: the same strategy may appear with different options."""
    if isinstance(items, (str, StrategySpec)):
        items = [items]
    if not isinstance(items, Sequence) or not items:
        raise OptionError("strategies", "must be a non-empty list of strategy specs", choices=default_strategies())
    out: list[StrategySpec] = []
    for k, item in enumerate(items):
        field = f"strategies[{k}]"
        try:
            spec = _one(item, field)
            if model is not None:
                make_strategy(spec.name, spec.options).resolve(model)
        except AllocatorError as exc:
            # Say which spec failed; keep the original error's type, message and choices.
            err = type(exc)(field, f"{item!r}: {exc.message}")
            err.choices = exc.choices
            raise err from None
        if any(s.label == spec.label for s in out):
            raise OptionError(field, f"duplicate strategy {spec.label!r}; give each spec once")
        out.append(spec)
    return tuple(out)
