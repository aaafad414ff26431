"""The request bodies that name a strategy, generated from the library's strategy registry.

Every request of ``/v1/allocate``, ``/v1/allocate/batch``, ``/v1/compare`` (each entry) and
``/v1/hold``, ``/v1/recording`` is a union over ``strategy``: one member per registered strategy, ``<Class><Endpoint>``
(e.g. ``NonnegativeQPAllocate``), holding the endpoint's own fields, ``strategy`` and ``options``
(the strategy's generated :func:`~service.schemas.options.options_model`). :func:`request_schemas`
builds all four at app-creation time (``create_app``), so registering a strategy in
``allocator.formulations`` is all it takes to serve it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Literal

from pydantic import Field, create_model

from allocator.formulations import DEFAULT_STRATEGY, STRATEGIES, Strategy

from .allocate import AllocateFields
from .batch import BatchFields
from . import common
from .common import GENERATED, OpenAPIDiscriminator, RequestModel, generated, tagged_union
from .compare import MAX_COMPARE_STRATEGIES, CompareEntryFields, CompareFields
from .hold import HoldFields
from .recording import RecordingFields
from .options import options_model
from .sequence import SequenceFields

__all__ = ["RequestSchemas", "request_schemas", "strategy_union"]


@dataclass(frozen=True)
class RequestSchemas:
    """The request types of one app, built from one set of strategies."""

    strategies: tuple[str, ...]
    default: str | None
    allocate: Any
    batch: Any
    compare: type[RequestModel]
    hold: Any
    recording: Any = None
    sequence: Any = None


def strategy_union(base: type[RequestModel], suffix: str, classes: tuple[type[Strategy], ...], default: str | None,
                   summary: str) -> tuple[Any, dict[str, type[RequestModel]]]:
    """A union over ``strategy`` of ``base`` + ``strategy`` + ``options``, one member per class.
    ``default`` is the strategy used when the field is absent (``None``: the field is required).
    Returns the union and its members by strategy name."""
    members: dict[str, type[RequestModel]] = {}
    for cls in classes:
        opts = options_model(cls)
        has_default = cls.name == default
        members[cls.name] = generated(create_model(
            f"{cls.__name__}{suffix}",
            __base__=base,
            __doc__=f"{summary} with strategy {cls.name}: {cls.description}",
            strategy=(Literal[cls.name], Field(cls.name if has_default else ...,  # type: ignore[valid-type]
                                                description="Strategy (GET /v1/strategies lists them).")),
            options=(opts, Field(default_factory=opts, description=f"Options of {cls.name}; absent ones take the "
                                 "library's defaults (GET /v1/strategies).")),
        ))
    names = tuple(members)

    def pick(v: Any) -> str | None:
        s = v.get("strategy", default) if isinstance(v, dict) else getattr(v, "strategy", None)
        return s if isinstance(s, str) and s in members else None

    # Published with an OpenAPI discriminator on ``strategy`` (a generated client picks the member by it);
    # the default member alone leaves ``strategy`` optional, so a body without it is still that strategy.
    union = tagged_union("unknown_strategy", members, pick, "strategy must be one of {choices}",
                         {"choices": ", ".join(names)}, discriminator=OpenAPIDiscriminator("strategy", names, default))
    return union, members


def request_schemas(strategies: Mapping[str, type[Strategy]] | None = None) -> RequestSchemas:
    """The request types for ``strategies`` (default: the library's registry as it is now)."""
    registry = STRATEGIES if strategies is None else strategies
    return _build(tuple(registry.values()))


@lru_cache(maxsize=8)
def _build(classes: tuple[type[Strategy], ...]) -> RequestSchemas:
    names = tuple(c.name for c in classes)
    default = DEFAULT_STRATEGY if DEFAULT_STRATEGY in names else None
    allocate, _ = strategy_union(AllocateFields, "Allocate", classes, default, "Allocate one torque")
    batch, _ = strategy_union(BatchFields, "Batch", classes, default, "Allocate a batch of torques")
    hold, _ = strategy_union(HoldFields, "Hold", classes, default, "Hold a gaze")
    recording, _ = strategy_union(RecordingFields, "Recording", classes, default, "Process a tracker recording")
    entry, members = strategy_union(CompareEntryFields, "Entry", classes, None, "One compare entry")
    seq_classes = tuple(c for c in classes if c.sequence is not None)  # each strategy declares it
    sequence = strategy_union(SequenceFields, "Sequence", seq_classes, default if any(c.name == default for c in seq_classes)
                              else None, "Allocate a time series of torques")[0] if seq_classes else None
    every: Callable[[], list[Any]] = lambda: [m(strategy=n) for n, m in members.items()]  # noqa: E731
    compare = generated(create_model(
        "CompareRequest",
        __base__=CompareFields,
        __doc__="Torques and the strategies to run them through (default: every strategy with default options).",
        strategies=(list[entry], Field(  # type: ignore[valid-type]
            default_factory=every, min_length=1, max_length=MAX_COMPARE_STRATEGIES,
            description=f"1…{MAX_COMPARE_STRATEGIES} strategies with their options (default: every strategy, "
            "default options).",
        )),
    ))
    return RequestSchemas(strategies=names, default=default, allocate=allocate, batch=batch, compare=compare, hold=hold,
                          sequence=sequence, recording=recording)


def rebuild_generated(name: str, state: dict[str, Any], strategies: tuple[type, ...] = ()) -> RequestModel:
    """A generated request (class ``name``, pydantic ``state``) rebuilt in a solver process: when the
    process has not generated its schemas yet, the sender's strategies are registered and they are
    (:data:`service.schemas.common.REBUILDER`)."""
    if name not in GENERATED:  # a fresh solver process: generate the sender's request schemas once
        from allocator.formulations import register_strategy

        for s in strategies:
            if STRATEGIES.get(s.name) is not s:
                register_strategy(s, replace=True)
        request_schemas()
    cls = GENERATED[name]
    obj = cls.__new__(cls)
    obj.__setstate__(state)
    return obj


# Registered here, below the classes' base: the generated classes pickle through this function.
common.REBUILDER = rebuild_generated
