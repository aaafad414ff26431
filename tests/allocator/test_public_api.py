"""The package exports what it claims (two tiers), and the strategy catalogue is complete."""

import ast
import importlib
import inspect
import re
from pathlib import Path

import pytest

import allocator
import allocator.model

ROOT = Path(__file__).resolve().parents[2]

#: Tier 2: the public submodules, each with its own ``__all__``.
PUBLIC_MODULES = (
    "allocator.model", "allocator.geometry", "allocator.problem", "allocator.certify", "allocator.groups",
    "allocator.solvers", "allocator.formulations", "allocator.comparison", "allocator.dynamics",
    "allocator.reproduction", "allocator.recording",
)
#: What tier 1 must stay: what a user calls, and nothing low-level.
TIER1_LOW_LEVEL = ("build_problem", "kkt_violation", "listing_rotation_matrices", "gaze_rotations",
                   "group_constraints", "AllocationProblem", "resolve_model", "parse_strategy_spec")


def _documented(module, name: str) -> bool:
    """A class or function has its own docstring; a constant is named in the module docstring or has a
    ``#:`` comment where it is defined."""
    obj = getattr(module, name)
    if inspect.isclass(obj) or inspect.isfunction(obj) or inspect.ismodule(obj):
        return bool(inspect.getdoc(obj))
    if re.search(rf"\b{re.escape(name)}\b", module.__doc__ or ""):
        return True
    for src in (ROOT / "allocator").rglob("*.py"):
        if re.search(rf"^#:.*\n{re.escape(name)}\s*[:=]", src.read_text(), re.M):
            return True
    return False


@pytest.mark.parametrize("name", ("allocator",) + PUBLIC_MODULES)
def test_every_public_module_exports_what_it_claims(name):
    module = importlib.import_module(name)
    assert module.__doc__ and module.__doc__.strip(), f"{name} has no docstring"
    names = module.__all__
    assert len(set(names)) == len(names), name
    for n in names:
        assert hasattr(module, n), f"{name}.{n} is in __all__ but missing"
        assert not n.startswith("_") or n == "__version__", f"{name}.{n} is private"
        if n != "__version__":
            assert _documented(module, n), f"{name}.{n} is not documented"


def test_top_level_is_the_user_tier():
    assert len(allocator.__all__) <= 36  # 33 + the recording pipeline (2) + its error
    for n in TIER1_LOW_LEVEL:
        assert n not in allocator.__all__ and not hasattr(allocator, n), n
    for n in ("allocate", "allocate_batch", "strategies", "backends", "EyeModel", "bundled_models", "compare",
              "simulate", "hold", "AllocationResult", "BatchResult", "AllocatorError", "STATUSES"):
        assert n in allocator.__all__, n


def _private_imports(path: Path, package: str | None) -> list[str]:
    """Imports of a private module or name of the ``allocator`` package, absolute or relative."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            mods = [a.name for a in node.names]
            names: list[str] = []
        elif isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            if node.level:
                if package is None:
                    continue
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                mod = ".".join(base + ([mod] if mod else []))
            mods, names = [mod], [a.name for a in node.names]
        elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "allocator":
            if node.attr.startswith("_") and node.attr != "__version__":
                out.append(f"{path.relative_to(ROOT)}:{node.lineno} allocator.{node.attr}")
            continue
        else:
            continue
        for mod in mods:
            parts = mod.split(".")
            if parts[0] != "allocator":
                continue
            # allocator.cli's own private helpers (cli._common) are its business; the rest is not.
            own = package is not None and mod.startswith(package + ".")
            if any(p.startswith("_") for p in parts[1:]) and not own:
                out.append(f"{path.relative_to(ROOT)}:{node.lineno} {mod}")
            out += [f"{path.relative_to(ROOT)}:{node.lineno} {mod}.{n}" for n in names
                    if n.startswith("_") and n != "__version__" and not own]
    return out


#: Benchmarks whose subject is an engine's internal tier (the bounded-QP engine's tiers and problem
#: sets, recruitment's two exact LP paths side by side): they time private solvers on purpose.
INTERNAL_BENCHMARKS = {"benchmarks/qp_sets.py", "benchmarks/qp_tiers.py", "benchmarks/recruitment.py"}


def test_no_package_imports_private_allocator_names():
    found = []
    for top in ("service", "benchmarks", "tools", "docker"):
        for path in sorted((ROOT / top).rglob("*.py")):
            if str(path.relative_to(ROOT)) not in INTERNAL_BENCHMARKS:
                found += _private_imports(path, None)
    for path in sorted((ROOT / "allocator" / "cli").rglob("*.py")):
        found += _private_imports(path, "allocator.cli")
    assert not found, "private allocator imports:\n" + "\n".join(found)


def test_the_scan_finds_private_imports(tmp_path):
    """The scanner above is not vacuous."""
    p = ROOT / "tests" / "allocator" / "_scan_probe.py"
    p.write_text("import allocator._model\nfrom allocator.formulations._qp_backends import x\n"
                 "from allocator.problem import _hidden\nfrom .._api import _parse_value\nallocator._errors\n"
                 "from ._common import ok\n")
    try:
        found = _private_imports(p, "allocator.cli")
    finally:
        p.unlink()
    assert len(found) == 6, found  # _model, _qp_backends, _hidden, _api, _parse_value, allocator._errors


def test_strategy_catalogue():
    cat = {s["name"]: s for s in allocator.strategies()}
    assert set(cat) == {"pseudo_inverse", "nonnegative_qp", "min_activation", "recruitment"}
    for s in cat.values():
        assert s["description"]
        for o in s["options"]:
            assert {"name", "type", "default", "unit", "doc"} <= set(o)
    backend = next(o for o in cat["nonnegative_qp"]["options"] if o["name"] == "backend")
    # The default first; its former name "active_set" stays accepted (an alias, listed last).
    assert backend["choices"][0] == "dual_newton" and backend["choices"][-1] == "active_set"
    assert set(backend["choices"]) <= {"dual_newton", "active_set", "clarabel", "osqp", "daqp", "quadprog", "cvxpy"}
    assert set(allocator.backends()) >= {"dual_newton", "clarabel", "osqp", "daqp", "cvxpy"}


def test_result_to_dict_is_keyed_by_muscle_name():
    r = allocator.allocate([0, 0, 5.0])
    d = r.to_dict()
    assert set(d["forces"]) == set(allocator.model.HUMAN_MUSCLES) == set(d["tensions"])
    assert d["status"] == "optimal" and len(d["residual_torque"]) == 3
    import json

    json.dumps(d)
    b = allocator.allocate_batch([[0, 0, 5.0], [1, 0, 0]]).to_dict()
    json.dumps(b)
    assert len(b["tensions"]) == 2 and len(b["tensions"][0]) == 6
