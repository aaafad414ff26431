"""``eye-alloc reproduce --out docs/reproduction`` regenerates the checked-in report byte for byte.

Every file is compared, the PNG figures included: they are written without metadata and plot data
with round-off removed (``allocator._plotting``), and the text and JSON round printed numbers
(``allocator.reproduction.stable``). "Byte for byte" holds on one platform (the same numpy/BLAS and
matplotlib/freetype build); on another, regenerate with the command above and review the diff.
A failure here after a change to the physics or the solvers means: regenerate, read the diff of
``report.md``, commit both.
"""

from pathlib import Path

import pytest

from allocator.cli import main

CHECKED_IN = Path(__file__).resolve().parents[2] / "docs" / "reproduction"


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduction")
    assert main(["reproduce", "--out", str(out)]) == 0
    return out


def test_same_files(regenerated):
    assert sorted(p.name for p in regenerated.iterdir()) == sorted(p.name for p in CHECKED_IN.iterdir())


@pytest.mark.parametrize("name", sorted(p.name for p in CHECKED_IN.iterdir()))
def test_file_is_byte_identical(regenerated, name):
    new, old = (regenerated / name).read_bytes(), (CHECKED_IN / name).read_bytes()
    if name.endswith((".md", ".json")) and new != old:
        import difflib

        diff = "".join(list(difflib.unified_diff(old.decode().splitlines(True), new.decode().splitlines(True),
                                                 f"docs/reproduction/{name}", "regenerated"))[:40])
        pytest.fail(f"{name} drifted from the checked-in report; regenerate with "
                    f"`eye-alloc reproduce --out docs/reproduction`:\n{diff}")
    assert new == old, f"{name} drifted; regenerate with `eye-alloc reproduce --out docs/reproduction`"


def test_rerun_is_identical(regenerated, tmp_path):
    """Two runs in one process agree too (no state leaks between runs, e.g. a cached figure)."""
    assert main(["reproduce", "--out", str(tmp_path)]) == 0
    for p in regenerated.iterdir():
        assert (tmp_path / p.name).read_bytes() == p.read_bytes(), p.name
