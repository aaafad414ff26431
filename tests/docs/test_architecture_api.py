"""The API tables of docs/architecture.md ("Public API: two tiers") list exactly each public
``__all__``: the Tier 1 bullets are ``allocator.__all__`` (and the count in its heading), each Tier 2
row is its submodule's ``__all__`` — no name missing, none extra (issue 20 item 6)."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[2] / "docs" / "architecture.md"
NAME = re.compile(r"`([A-Za-z_][A-Za-z0-9_]*)`")


def _section() -> str:
    text = DOC.read_text(encoding="utf-8")
    start = text.index("## Public API: two tiers")
    end = text.find("\n## ", start + 1)
    return text[start:end if end > 0 else None]


def _tier1() -> tuple[int, list[str]]:
    sec = _section()
    head = re.search(r"\*\*Tier 1, `allocator`: what a user calls \((\d+) names\)\.\*\*", sec)
    assert head, "Tier 1 heading with its name count"
    body = sec[head.end():sec.index("**Tier 2")]
    names = [n for line in body.splitlines() if line.startswith(("-", " ")) for n in NAME.findall(line)]
    return int(head.group(1)), names


def _tier2() -> dict[str, list[str]]:
    rows = {}
    for line in _section().splitlines():
        m = re.match(r"\| `allocator\.(\w+)` \| (.*) \|$", line)
        if m:
            rows[m.group(1)] = NAME.findall(m.group(2))
    return rows


def test_tier1_is_allocator_all():
    import allocator

    count, names = _tier1()
    assert sorted(names) == sorted(allocator.__all__)
    assert len(names) == len(set(names)) == count


def test_tier2_rows_are_the_submodules_all():
    rows = _tier2()
    assert set(rows) >= {"model", "geometry", "problem", "certify", "groups", "solvers", "formulations",
                         "comparison", "dynamics", "reproduction", "temporal", "recording"}
    for mod, names in rows.items():
        public = importlib.import_module(f"allocator.{mod}").__all__
        assert sorted(names) == sorted(public), (mod, sorted(set(names) ^ set(public)))


@pytest.mark.parametrize("mod", ["model", "geometry", "problem", "certify", "groups", "solvers", "formulations",
                                 "comparison", "dynamics", "reproduction", "temporal",
                                 "recording"])
def test_every_public_submodule_has_a_row(mod):
    assert mod in _tier2()


PATH_DOCS = ("architecture.md", "extending.md")
_PATH = re.compile(r"`([\w./-]+(?:\.py|\.json|\.md|/))`")


def _named_paths(page: str) -> list[str]:
    """The file and directory paths a page names in code spans (``allocator/_small.py``, ``routers/``,
    ``_qp_kernel.py``), URL paths (``/v1/…``) left out."""
    text = (DOC.parent / page).read_text(encoding="utf-8")
    return sorted({p for p in _PATH.findall(text) if not p.startswith("/") and "*" not in p})


@pytest.mark.parametrize("page", PATH_DOCS)
def test_every_module_path_a_page_names_exists(page):
    """After hand merges the maps must not name a module that moved or went: a path with a slash exists
    from the repository root or inside ``allocator/``, ``service/`` or ``tests/`` (the pages shorten
    ``allocator/formulations/…`` to ``formulations/…`` inside a package's row); a bare file name exists
    somewhere in the packages, the tests or the benchmarks."""
    root = DOC.parent.parent
    missing = []
    for p in _named_paths(page):
        if "/" in p:
            ok = any((root / base / p).exists() for base in ("", "allocator", "allocator/formulations", "service",
                                                              "tests"))
        else:
            ok = any(next((root / d).rglob(p), None) is not None
                     for d in ("allocator", "service", "tests", "benchmarks", "docs"))
        if not ok:
            missing.append(p)
    assert missing == [], f"{page} names paths that do not exist: {missing}"
