"""One-line start-up messages for bad environment variables (``make serve``, ``python -m service``,
the container launcher).

pydantic names a field in lower case (``batch_limit``) and prints a multi-line report; a user set
``BATCH_LIMIT``. :func:`describe` turns a :class:`pydantic.ValidationError` from
:class:`service.settings.Settings` into one line per variable: its name as written in the
environment, the value given (secrets hidden), the accepted type and range read from the field's own
constraints, and pydantic's reason.
"""

from __future__ import annotations

from typing import Any

import annotated_types as at
from pydantic import BaseModel, ValidationError

__all__ = ["describe", "accepted"]

_TYPE_WORDS = {int: "an integer", float: "a number", str: "text", bool: "true or false"}


def accepted(model: type[BaseModel], field: str) -> str:
    """What ``field`` accepts, in words: ``"an integer from 1 to 65535"``, ``"a number > 0 and ≤ 3600"``;
    ``""`` for a field without a numeric range (its validator's message says what it accepts)."""
    info = model.model_fields[field]
    kind = _TYPE_WORDS.get(info.annotation, None)
    lo = hi = None
    lo_open = hi_open = False
    for m in info.metadata:
        if isinstance(m, at.Ge):
            lo = m.ge
        elif isinstance(m, at.Gt):
            lo, lo_open = m.gt, True
        elif isinstance(m, at.Le):
            hi = m.le
        elif isinstance(m, at.Lt):
            hi, hi_open = m.lt, True
    if kind is None or (lo is None and hi is None):
        return ""
    fmt = lambda x: str(x) if isinstance(x, int) else f"{x:g}"  # noqa: E731
    if lo is not None and hi is not None and not (lo_open or hi_open):
        return f"{kind} from {fmt(lo)} to {fmt(hi)}"
    parts = []
    if lo is not None:
        parts.append(f"{'>' if lo_open else '≥'} {fmt(lo)}")
    if hi is not None:
        parts.append(f"{'<' if hi_open else '≤'} {fmt(hi)}")
    return f"{kind} {' and '.join(parts)}".strip()


def _shown(name: str, value: Any) -> str:
    if "TOKEN" in name:
        return "<hidden>"
    return repr(value)


def describe(exc: ValidationError, model: type[BaseModel]) -> str:
    """``"PORT='abc' is invalid: expected an integer from 1 to 65535 (Input should be a valid integer...)"``;
    several bad variables are joined by ``"; "`` on the same line."""
    problems = []
    for e in exc.errors():
        field = str(e["loc"][0]) if e["loc"] else ""
        name = field.upper()
        reason = e["msg"].removeprefix("Value error, ")
        if field in model.model_fields:
            want = accepted(model, field)
            why = f"expected {want} ({reason})" if want else reason
            problems.append(f"{name}={_shown(name, e.get('input'))} is invalid: {why}")
        else:
            problems.append(f"{name or 'settings'}: {reason}")
    return "; ".join(problems) if problems else str(exc).splitlines()[0]
