"""Strict JSON on stdout: no ``NaN`` or ``Infinity`` (not JSON; ``jq`` and most parsers reject them).

A non-finite number becomes ``null``, and the document says why under ``"null_reasons"``
(``{field path: reason}``), so a reader can tell "not defined here" from "missing".
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

__all__ = ["strict", "dumps"]

#: Said of a ``null`` whose caller gave no reason of its own.
NOT_FINITE = "not a finite number"


def strict(obj: Any, reasons: Mapping[str, str] | None = None, _path: str = "",
           _found: dict[str, str] | None = None) -> tuple[Any, dict[str, str]]:
    """``(copy of obj with non-finite floats → None, {path: reason})``; ``reasons`` maps a top-level key
    (or a full path such as ``final_off_axis_deg[1]``) to why it is undefined."""
    found = {} if _found is None else _found
    reasons = reasons or {}
    if isinstance(obj, float) and not math.isfinite(obj):
        top = _path.split("[", 1)[0].split(".", 1)[0]
        found[_path] = reasons.get(_path, reasons.get(top, NOT_FINITE))
        return None, found
    if isinstance(obj, Mapping):
        return {k: strict(v, reasons, f"{_path}.{k}" if _path else str(k), found)[0] for k, v in obj.items()}, found
    if isinstance(obj, (list, tuple)):
        return [strict(v, reasons, f"{_path}[{i}]", found)[0] for i, v in enumerate(obj)], found
    return obj, found


def dumps(obj: Any, reasons: Mapping[str, str] | None = None, indent: int | None = 2) -> str:
    """Strict JSON text of ``obj``; a mapping gains ``"null_reasons"`` when any value was not finite.
    Raises ``ValueError`` (``allow_nan=False``) if a non-finite number slipped through."""
    clean, found = strict(obj, reasons)
    if found and isinstance(clean, dict):
        # Group the reasons by top-level field: one line per field rather than per vector component.
        grouped: dict[str, str] = {}
        for path, why in found.items():
            grouped.setdefault(path.split("[", 1)[0], why)
        clean["null_reasons"] = grouped
    return json.dumps(clean, indent=indent, allow_nan=False)
