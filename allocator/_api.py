"""The public entry points: allocate one torque or a batch, list strategies, parse strategy specs."""

from __future__ import annotations

import json
from typing import Any

from ._errors import ModelError, OptionError, TorqueError
from ._model import EyeModel
from ._problem import build_problem
from ._result import AllocationResult, BatchResult
from .formulations import STRATEGIES, make_strategy
from .formulations._qp_backends import ALIASES, available_backends

__all__ = ["allocate", "allocate_batch", "strategies", "resolve_model", "parse_strategy_spec", "backends"]


def resolve_model(model: EyeModel | str | None, eye: str | None = None) -> EyeModel:
    """``None`` → the default model; a string → a bundled model by name; an :class:`EyeModel` as is.
    ``eye`` (``"right"``/``"left"``) mirrors the model when it is for the other eye."""
    if model is None:
        m = EyeModel.default()
    elif isinstance(model, str):
        m = EyeModel.named(model)
    elif isinstance(model, EyeModel):
        m = model
    else:
        raise ModelError("model", f"must be a model name or an EyeModel, got {type(model).__name__}")
    if eye is not None and eye != m.eye:
        if eye not in ("right", "left"):
            raise ModelError("eye", f"unknown eye {eye!r}", choices=("right", "left"))
        m = m.mirrored()
    return m


def allocate(
    torque: Any,
    *,
    strategy: str = "nonnegative_qp",
    model: EyeModel | str | None = None,
    gaze: Any = None,
    eye: str | None = None,
    **options: Any,
) -> AllocationResult:
    """Allocate one torque ``[x, y, z]`` (N·mm, head frame) to the model's muscles.

    ``gaze``: ``None`` (primary position), ``{"horizontal_deg", "vertical_deg"}`` (Fick, Listing's law),
    ``{"rotation_vector_deg"}`` or ``{"matrix"}``. ``options`` are the strategy's (see :func:`strategies`).
    """
    from ._problem import as_torques

    t = as_torques(torque, "torque")
    if t.shape[0] != 1 or (hasattr(torque, "__len__") and len(torque) != 3):
        raise TorqueError("torque", "must be one torque [x, y, z]; use allocate_batch for many")
    if isinstance(gaze, (list, tuple)):
        raise OptionError("gaze", "must be one gaze mapping; use allocate_batch with gazes=... for many")
    m = resolve_model(model, eye)
    strat = make_strategy(strategy, options)
    problem = build_problem(m, t, gaze, field="torque")
    return strat.run(problem).row(0)


def allocate_batch(
    torques: Any,
    *,
    strategy: str = "nonnegative_qp",
    model: EyeModel | str | None = None,
    gazes: Any = None,
    eye: str | None = None,
    **options: Any,
) -> BatchResult:
    """Allocate N torques (N, 3) N·mm in one vectorised call.

    ``gazes``: ``None`` or one gaze mapping for all rows, a sequence of N gaze mappings, an (N, 2) array
    of Fick ``[horizontal_deg, vertical_deg]``, or (N, 3, 3) rotation matrices.
    """
    m = resolve_model(model, eye)
    strat = make_strategy(strategy, options)
    problem = build_problem(m, torques, gazes)
    return strat.run(problem)


def strategies() -> list[dict[str, Any]]:
    """Every strategy with its description and options (name, type, default, unit, meaning)."""
    out = []
    for cls in STRATEGIES.values():
        d = cls.describe()
        for o in d["options"]:
            if o["name"] == "backend":
                o["choices"] = list(available_backends()) + list(ALIASES)  # aliases: accepted former names
        out.append(d)
    return out


def backends() -> tuple[str, ...]:
    """Backends of ``nonnegative_qp`` available on this machine, default first (the alias
    ``active_set`` of ``dual_newton`` is accepted as an option value but not listed)."""
    return available_backends()


def _parse_value(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        pass
    if "," in text:
        return [_parse_value(p) for p in text.split(",")]
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    return text


def parse_strategy_spec(spec: str) -> tuple[str, dict[str, Any]]:
    """``"name"`` or ``"name:key=value,key=value"`` → (name, options).

    Values are JSON when they parse as JSON (numbers, ``true``, ``{"SO": 0.5}``, ``[1, 2]``), else a
    comma-separated list continues until the next ``key=``: ``"pseudo_inverse:muscles_off=SO,IR,redistribute=true"``.
    """
    if not isinstance(spec, str) or not spec.strip():
        raise OptionError("strategy", "must be a non-empty string such as 'nonnegative_qp:backend=osqp'")
    name, _, rest = spec.strip().partition(":")
    options: dict[str, Any] = {}
    if rest:
        parts: list[str] = []
        depth = 0
        buf = ""
        for ch in rest:
            depth += ch in "[{"
            depth -= ch in "]}"
            if ch == "," and depth == 0:
                parts.append(buf)
                buf = ""
            else:
                buf += ch
        parts.append(buf)
        key = None
        for p in parts:
            if "=" in p and not p.startswith(("[", "{")):
                key, _, val = p.partition("=")
                key = key.strip()
                if not key:
                    raise OptionError("strategy", f"empty option name in {spec!r}")
                options[key] = val
            elif key is None:
                raise OptionError("strategy", f"expected key=value after ':' in {spec!r}")
            else:
                options[key] = f"{options[key]},{p}"
        options = {k: _parse_value(v) for k, v in options.items()}
    return name.strip(), options
