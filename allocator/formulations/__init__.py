"""Strategy registry: one formulation per module, registered by name."""

from __future__ import annotations

from typing import Any

from .._errors import UnknownStrategyError
from ._base import RawSolution, Strategy
from .min_activation import MinActivation
from .nonnegative_qp import NonnegativeQP
from .pseudo_inverse import PseudoInverse
from .recruitment import Recruitment

__all__ = ["STRATEGIES", "Strategy", "RawSolution", "get_strategy", "make_strategy"]

STRATEGIES: dict[str, type[Strategy]] = {cls.name: cls for cls in (PseudoInverse, NonnegativeQP, MinActivation, Recruitment)}


def get_strategy(name: str) -> type[Strategy]:
    if not isinstance(name, str) or name not in STRATEGIES:
        raise UnknownStrategyError("strategy", f"unknown strategy {name!r}", choices=STRATEGIES)
    return STRATEGIES[name]


def make_strategy(name: str, options: dict[str, Any]) -> Strategy:
    return get_strategy(name)(**options)
