"""The response examples in service/openapi_examples/*.json are what the app returns today: one generator
(``service.examples_generator.generate``, what ``make openapi`` runs) is run again and its output compared with
the checked-in files, with one tolerance, leaving out what depends on the machine (timings, the
backends installed here)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from service import examples, examples_generator

#: The one tolerance: the files hold 6 significant digits; anything beyond round-off is drift.
REL, ABS = 1e-5, 1e-9


def _close(a, b, path="$"):
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), f"{path}: keys {sorted(a)} vs {sorted(b)}"
        for k in a:
            _close(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{path}: lengths {len(a)} vs {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            _close(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and not isinstance(b, bool) and isinstance(b, (int, float)):
        assert math.isclose(a, b, rel_tol=REL, abs_tol=ABS), f"{path}: {a} vs {b} (run `make openapi`)"
    else:
        assert a == b, f"{path}: {a!r} vs {b!r} (run `make openapi`)"


@pytest.fixture(scope="module")
def regenerated(client):
    return examples_generator.generate(client.app)


def test_every_endpoint_has_its_examples_file():
    files = {p.stem for p in examples.EXAMPLES_DIR.glob("*.json")}
    assert files == set(examples.ENDPOINTS)
    for name, (_, _, requests) in examples.ENDPOINTS.items():
        stored = examples.load_responses(name)
        assert stored, name
        if requests is not None:
            assert set(stored) == set(requests), name


@pytest.mark.parametrize("name", list(examples.ENDPOINTS))
def test_examples_have_not_drifted(regenerated, name):
    stored = json.loads((examples.EXAMPLES_DIR / f"{name}.json").read_text(encoding="utf-8"))
    _close(examples_generator.machine_independent(name, stored), examples_generator.machine_independent(name, regenerated[name]), name)


def test_the_drift_check_can_fail(regenerated):
    stored = examples.load_responses("allocate")
    bumped = json.loads(json.dumps(stored))
    key = next(iter(bumped))
    muscle = bumped[key]["muscles"][1]
    bumped[key]["forces"][muscle] *= 1.001
    with pytest.raises(AssertionError, match="forces"):
        _close(bumped, examples_generator.machine_independent("allocate", regenerated["allocate"]), "allocate")


def test_machine_dependent_fields_are_left_out():
    got = examples_generator.machine_independent("strategies", examples.load_responses("strategies"))
    body = got["strategies"]
    assert "backends" not in body
    for s in body["strategies"]:
        for o in s["options"]:
            assert o["name"] != "backend" or "choices" not in o
    alloc = examples_generator.machine_independent("allocate", examples.load_responses("allocate"))
    assert all("solve_time_s" not in v for v in alloc.values())
    # the files themselves hold one fixed timing, so that regenerating does not churn them
    assert {v["solve_time_s"] for v in examples.load_responses("allocate").values()} == {examples.FIXED_SOLVE_TIME_S}


def test_the_spec_serves_the_files(client):
    doc = client.get("/openapi.json").json()
    for name, (method, path, _) in examples.ENDPOINTS.items():
        served = doc["paths"][path][method.lower()]["responses"]["200"]["content"]["application/json"]["examples"]
        # As the files have them, nulls included (FastAPI's exclude_none would drop them; service.openapi
        # puts the examples back: a null field is what the server sends).
        want = examples.load_responses(name)
        assert {k: v["value"] for k, v in served.items()} == want, name


def test_the_examples_are_package_data_of_every_install():
    """The response examples live inside the service package and pyproject ships them, so a wheel (not only
    the editable checkout or the image) serves /openapi.json with its examples."""
    import tomllib

    from service import examples

    assert examples.EXAMPLES_DIR.parent == Path(examples.__file__).resolve().parent
    cfg = tomllib.loads((Path(examples.__file__).resolve().parents[1] / "pyproject.toml").read_text(encoding="utf-8"))
    globs = cfg["tool"]["setuptools"]["package-data"]["service"]
    files = sorted(examples.EXAMPLES_DIR.glob("*.json"))
    assert files and all(any(f.relative_to(examples.EXAMPLES_DIR.parent).match(g) for g in globs) for f in files)
