"""No import circles in ``allocator/`` or ``service/`` (docs/architecture.md: imports go downwards only).

The graph is read from the source with :mod:`ast`, not by importing it, so an import inside a function
counts as much as one at the top of a module: both run, only at different times, and a circle through a
function-level import is still a circle in the design. Not counted: imports under ``if TYPE_CHECKING:``
(they never run), under ``if __name__ == "__main__":`` (they run only when the file is the program,
as the module ``__main__``, which nothing imports) and imports of anything outside the two packages.

Importing ``a.b.c`` also runs the ``__init__`` of ``a.b`` (and ``a``), so an import of ``a.b.c`` is an
edge to ``a.b.c`` and to each package on its way that the importing module is not itself inside (every
module of ``allocator`` imports the package ``allocator`` implicitly; that edge is its own nesting, not a
dependency).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("allocator", "service")


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def _never_imported(test: ast.expr) -> bool:
    """``TYPE_CHECKING`` or ``__name__ == "__main__"``: code that does not run when the module is imported."""
    if isinstance(test, ast.Compare) and isinstance(test.left, ast.Name) and test.left.id == "__name__":
        return any(isinstance(c, ast.Constant) and c.value == "__main__" for c in test.comparators)
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(tree: ast.AST):
    """Every Import / ImportFrom node that runs when the module is imported or its functions are called
    (not under ``if TYPE_CHECKING:`` or ``if __name__ == "__main__":``), at any depth."""
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and _never_imported(node.test):
            stack.extend(node.orelse)
            continue
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        stack.extend(ast.iter_child_nodes(node))


def _targets(name: str, is_package: bool, node: ast.AST, modules: dict[str, Path]) -> set[str]:
    """The modules of ours that ``node`` (in module ``name``) imports, without its ancestors."""
    if isinstance(node, ast.Import):
        found = {a.name for a in node.names}
    else:
        if node.level:
            base = name.split(".") if is_package else name.split(".")[:-1]
            base = base[: len(base) - (node.level - 1)]
            mod = ".".join(base + ([node.module] if node.module else []))
        else:
            mod = node.module or ""
        found = {mod}
        for a in node.names:
            if f"{mod}.{a.name}" in modules:  # `from pkg import submodule`
                found.add(f"{mod}.{a.name}")
    out = set()
    own = name.split(".")
    for target in found:
        parts = target.split(".")
        while parts and ".".join(parts) not in modules:  # `import a.b.attr` names a module a.b
            parts.pop()
        for k in range(1, len(parts) + 1):
            candidate = ".".join(parts[:k])
            if candidate in modules and own[:k] != parts[:k]:
                out.add(candidate)
    out.discard(name)
    return out


def import_graph() -> dict[str, set[str]]:
    modules = _modules()
    graph = {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        is_package = path.name == "__init__.py"
        edges: set[str] = set()
        for node in _imports(tree):
            edges |= _targets(name, is_package, node, modules)
        graph[name] = edges
    return graph


def components(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    comps: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                comps.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return comps


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One circle (module → … → the same module) through each strongly connected component, shortest
    first."""
    out = []
    for comp in components(graph):
        members = set(comp)
        start = comp[0]
        # Breadth-first from start back to start inside the component: one concrete circle to show.
        prev: dict[str, str] = {}
        frontier = [start]
        found = None
        while frontier and found is None:
            nxt = []
            for v in frontier:
                for w in sorted(graph[v] & members):
                    if w == start:
                        found = v
                        break
                    if w not in prev:
                        prev[w] = v
                        nxt.append(w)
                if found is not None:
                    break
            frontier = nxt
        path = [start]
        v = found
        while v != start:
            path.append(v)
            v = prev[v]
        out.append([start] + path[1:][::-1] + [start])
    return sorted(out, key=len)


def test_the_graph_sees_module_and_function_level_imports():
    graph = import_graph()
    # Module level: the package imports its API module.
    assert "allocator._api" in graph["allocator"]
    # Function level: the warm-up imports the API inside warm_up().
    assert "allocator._api" in graph["allocator._warmup"]


def test_the_cycle_finder_finds_a_circle():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(g) == [["a", "b", "c", "a"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


@pytest.mark.parametrize("package", PACKAGES)
def test_no_import_circles(package):
    graph = {k: v for k, v in import_graph().items() if k == package or k.startswith(package + ".")}
    found = cycles(graph)
    knots = ", ".join(str(len(c)) for c in components(graph))
    assert not found, (f"{len(found)} import circle(s) in {package}/ (knots of {knots} modules), e.g.: "
                       + "; ".join(" -> ".join(c) for c in found))
