"""The paper's Table 4 muscle groups, translated from its (SR, SO, LR, MR, IR, IO) order by name."""

from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources
from typing import Any

import numpy as np

from ._errors import OptionError
from ._model import EyeModel

__all__ = ["GROUPS", "paper_table4", "group_off_muscles", "group_constraints"]

GROUPS = ("elevation", "depression", "adduction", "abduction", "extorsion", "intorsion")


@lru_cache(maxsize=1)
def paper_table4() -> dict[str, Any]:
    """The raw Table 4 data (package data ``paper_groups.json``), in the paper's muscle order."""
    return json.loads((resources.files("allocator") / "data" / "paper_groups.json").read_text())


def group_off_muscles(group: str) -> tuple[str, ...]:
    """Muscle names a Table 4 group switches off (each row of A selects one muscle, α = 0)."""
    if group not in GROUPS:
        raise OptionError("options.group", f"unknown group {group!r}", choices=GROUPS)
    t = paper_table4()
    order = t["paper_muscle_order"]
    rows = np.asarray(t["groups"][group]["A"], dtype=float)
    return tuple(order[int(np.flatnonzero(r)[0])] for r in rows)


def group_constraints(group: str, model: EyeModel) -> tuple[np.ndarray, np.ndarray]:
    """(A, α) of a Table 4 group with A's columns in ``model.muscles`` order (by name)."""
    if group not in GROUPS:
        raise OptionError("options.group", f"unknown group {group!r}", choices=GROUPS)
    t = paper_table4()
    order = t["paper_muscle_order"]
    A_paper = np.asarray(t["groups"][group]["A"], dtype=float)
    A = np.zeros((A_paper.shape[0], model.n_muscles))
    for j, name in enumerate(order):
        A[:, model.index(name, "options.group")] = A_paper[:, j]
    return A, np.asarray(t["groups"][group]["alpha"], dtype=float)
