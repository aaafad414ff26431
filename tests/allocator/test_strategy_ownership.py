"""Strategies own their whole contract: outside a strategy's own module no code dispatches on its
name (issue 20 item 3). The generic modules — the public API, the fast path's driver, the strategy
interface and its shared helpers, the service (its cost gate ``service/costs.py`` included: it reads
the strategies' cost declarations; except ``service/examples.py``, whose example requests are data) —
hold no string constant equal to a registered strategy's name and no comparison of a ``name`` with
constants. (The registry, ``allocator/formulations/__init__.py``, names the default strategy: that
is its job.) Docstrings and descriptions may mention a strategy (they contain the name,
they are not equal to it)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from allocator.formulations import STRATEGIES

ROOT = Path(__file__).resolve().parents[2]
GENERIC = ["allocator/_api.py", "allocator/_small.py", "allocator/formulations/_base.py",
           "allocator/formulations/_results.py", "allocator/formulations/_one_row.py"]
#: The recording pipeline's allocation and price read the strategies' declarations (box_optimal, row_boxes).
RECORDING = ["allocator/recording/allocation.py", "allocator/recording/cost.py", "allocator/recording/pipeline.py"]
SERVICE = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "service").rglob("*.py")
                 if p.name != "examples.py")


def _offences(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set(STRATEGIES)
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value in names:
            out.append(f"{path.name}:{node.lineno}: the constant {node.value!r}")
        if isinstance(node, ast.Compare):
            sides = [node.left, *node.comparators]
            if any(isinstance(s, ast.Attribute) and s.attr == "name" for s in sides) and any(
                    isinstance(s, ast.Constant) or (isinstance(s, (ast.Tuple, ast.List, ast.Set))
                                                    and all(isinstance(e, ast.Constant) for e in s.elts))
                    for s in sides):
                out.append(f"{path.name}:{node.lineno}: a comparison of a .name")
    return out


@pytest.mark.parametrize("rel", GENERIC + RECORDING + SERVICE)
def test_generic_modules_name_no_strategy(rel):
    path = ROOT / rel
    assert _offences(path) == []


def test_the_check_finds_a_dispatch_by_name(tmp_path):
    """The check above can fail: a module dispatching by name is caught."""
    bad = tmp_path / "bad.py"
    bad.write_text(f"def f(s):\n    if s.name == {next(iter(STRATEGIES))!r}:\n        return 1\n", encoding="utf-8")
    assert len(_offences(bad)) == 2
