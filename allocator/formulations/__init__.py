"""Strategy registry: one formulation per module, registered by name.

This registry is the single source of truth for which strategies exist and which options they take:
the library's :func:`allocator.allocate`, the CLI and the service (its request schemas are generated
from each strategy's :attr:`Strategy.options_spec` when the app is created) all read it. Adding a
strategy is one module defining a :class:`Strategy` subclass plus one :func:`register_strategy` call
(``docs/extending.md``).
"""

from __future__ import annotations

import re
from typing import Any

from .._errors import UnknownStrategyError
from .._options import KINDS, OptionSpec
from ._base import TOLERANCE_SPEC, FastAnswer, FastRequest, RawSolution, Strategy
from ._cost import Cost
from .min_activation import MinActivation
from .nonnegative_qp import NonnegativeQP
from .pseudo_inverse import PseudoInverse
from .recruitment import Recruitment

__all__ = [
    "Cost",
    "DEFAULT_STRATEGY",
    "KINDS",
    "OptionSpec",
    "TOLERANCE_SPEC",
    "STRATEGIES",
    "Strategy",
    "RawSolution",
    "FastAnswer",
    "FastRequest",
    "get_strategy",
    "make_strategy",
    "register_strategy",
    "unregister_strategy",
]

#: name → Strategy subclass, in registration order (the order the service lists them in).
STRATEGIES: dict[str, type[Strategy]] = {}

#: The strategy a request without one gets (as :func:`allocator.allocate`'s default).
DEFAULT_STRATEGY = "nonnegative_qp"

_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


def register_strategy(cls: type[Strategy], *, replace: bool = False) -> type[Strategy]:
    """Add ``cls`` to the registry under ``cls.name`` and return it (usable as a class decorator).

    Checked here, so that a mistake fails at import rather than in a request: the name is a lowercase
    identifier and not taken (unless ``replace``); ``description`` is a non-empty string;
    ``options_spec`` is a tuple of :class:`~allocator._options.OptionSpec` with distinct names, among
    them ``tolerance`` (the base class reads it).
    """
    if not (isinstance(cls, type) and issubclass(cls, Strategy)):
        raise TypeError(f"register_strategy: {cls!r} is not a Strategy subclass")
    name = getattr(cls, "name", None)
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(f"register_strategy: {cls.__name__}.name must be a lowercase identifier, got {name!r}")
    if name in STRATEGIES and STRATEGIES[name] is not cls and not replace:
        raise ValueError(f"register_strategy: a strategy named {name!r} is already registered")
    if not isinstance(getattr(cls, "description", None), str) or not cls.description.strip():
        raise ValueError(f"register_strategy: {cls.__name__}.description must be a non-empty string")
    specs = getattr(cls, "options_spec", None)
    if not isinstance(specs, tuple) or not all(isinstance(s, OptionSpec) for s in specs):
        raise ValueError(f"register_strategy: {cls.__name__}.options_spec must be a tuple of OptionSpec")
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise ValueError(f"register_strategy: {cls.__name__}.options_spec repeats an option name")
    if "tolerance" not in names:
        raise ValueError(f"register_strategy: {cls.__name__}.options_spec must include TOLERANCE_SPEC")
    STRATEGIES[name] = cls
    return cls


def unregister_strategy(name: str) -> type[Strategy]:
    """Remove a strategy from the registry (tests, plugins) and return its class."""
    cls = get_strategy(name)
    del STRATEGIES[name]
    return cls


def get_strategy(name: str) -> type[Strategy]:
    """The strategy class registered as ``name``; :class:`UnknownStrategyError` listing the choices otherwise."""
    if not isinstance(name, str) or name not in STRATEGIES:
        raise UnknownStrategyError("strategy", f"unknown strategy {name!r}", choices=STRATEGIES)
    return STRATEGIES[name]


def make_strategy(name: str, options: dict[str, Any]) -> Strategy:
    """An instance of strategy ``name`` holding ``options`` (checked against its option names)."""
    return get_strategy(name)(**options)


for _cls in (PseudoInverse, NonnegativeQP, MinActivation, Recruitment):
    register_strategy(_cls)
