"""Every example in README.md and docs/*.md runs and shows what it says, so the docs cannot drift.

* ```` ```python ```` blocks: those with ``>>>`` prompts run as doctests; the others run as scripts.
  The blocks of one page share one namespace, in page order, in a scratch directory.
* ```` ```console ```` blocks: every ``$ command`` runs (``eye-alloc`` as ``python -m allocator.cli``,
  ``make serve`` as ``python -m service``, ``curl``/``python3`` against a real uvicorn started on a free
  loopback port, which replaces ``127.0.0.1:8000``) and its output must match what the page shows.
* Matching: numbers compare to 1e-6 relative (magnitudes below 1e-12, round-off, count as 0), ``…`` in
  the shown output stands for anything (a timing, an abridged list), and white space at line ends and
  line breaks are layout, not content (every run of white space compares as one space, every run of one
  box-drawing character as one).
* A block preceded by ``<!-- example: skip (reason) -->`` is not run (reported as skipped with the reason):
  e.g. commands that need Docker or take minutes. ``sh``/``bash`` blocks are command lists, not run.
"""

from __future__ import annotations

import doctest
import math
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
_FENCE = re.compile(r"^```([a-z]*)\n(.*?)^```", re.M | re.S)
_SKIP = re.compile(r"<!--\s*example:\s*skip\s*\(([^)]*)\)\s*-->\s*$")
_NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
_PY = [sys.executable]


def _blocks(page: Path) -> list[tuple[str, str, str | None, int]]:
    """(kind, body, skip reason, line) of every fenced block of ``page``."""
    text = page.read_text(encoding="utf-8")
    out = []
    for m in _FENCE.finditer(text):
        before = text[:m.start()].rstrip("\n").splitlines()
        skip = _SKIP.search(before[-1]) if before else None
        out.append((m.group(1), m.group(2), skip.group(1) if skip else None, text.count("\n", 0, m.start()) + 1))
    return out


def _cases() -> list:
    cases = []
    for page in PAGES:
        blocks = [b for b in _blocks(page) if b[0] in ("python", "console")]
        if any(kind == "python" for kind, *_ in blocks):
            cases.append(pytest.param(page, "python", id=f"{page.relative_to(ROOT)}:python"))
        for kind, body, skip, line in blocks:
            if kind == "console":
                marks = [pytest.mark.skip(reason=skip)] if skip else []
                cases.append(pytest.param(page, body, marks=marks, id=f"{page.relative_to(ROOT)}:{line}"))
    return cases


# ------------------------------------------------------------------------------------------- matching
def _close(a: str, b: str) -> bool:
    x, y = float(a), float(b)
    if abs(x) < 1e-12 and abs(y) < 1e-12:
        return True
    return math.isclose(x, y, rel_tol=1e-6, abs_tol=1e-12)


def matches(expected: str, got: str) -> tuple[bool, str]:
    """Whether ``got`` shows what ``expected`` shows (see the module docstring); with a reason when not."""
    def norm(s: str) -> str:
        # White space and the length of a table's rules are layout (column widths, wrapping), not content.
        return " ".join(re.sub(r"([\u2500-\u257f])\1+", r"\1", s).split())

    exp, out = norm(expected), norm(got)
    pattern, numbers, pos = [], [], 0
    for m in re.finditer(r"…|" + _NUMBER.pattern, exp):
        pattern.append(re.escape(exp[pos:m.start()]))
        if m.group() == "…":
            pattern.append(r".*?")
        else:
            pattern.append(r"(" + _NUMBER.pattern + r")")
            numbers.append(m.group())
        pos = m.end()
    pattern.append(re.escape(exp[pos:]))
    rx = "".join(pattern)
    m = re.fullmatch(rx, out, re.S)
    if m is None:
        return False, "the text differs"
    for want, have in zip(numbers, m.groups()):
        if not _close(want, have):
            return False, f"number {have} where the page shows {want}"
    return True, ""


def test_matching_rules_hold():
    assert matches("a 1.0 b", "a 1.0000000001 b")[0]
    assert not matches("a 1.0 b", "a 1.1 b")[0]
    assert matches("r [2.2e-16, 0]", "r [-1.1e-16, 0]")[0]
    assert matches('{"t": …, "x": 2}', '{"t": 0.0123, "x": 2}')[0]
    assert not matches("status: optimal", "status: unattainable")[0]
    assert matches("│ LR │  0.5 │", "│ LR     │    0.5000001 │")[0]


# ------------------------------------------------------------------------------------------- running
@pytest.fixture(scope="module")
def live(tmp_path_factory):
    from tests.service.conftest import start_live_server

    server = start_live_server(tmp_path_factory.mktemp("docs-live"), API_TOKEN="")
    yield server
    server.stop()


def _env() -> dict[str, str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "COLUMNS": "160", "NO_COLOR": "1", "TERM": "dumb"}
    for k in ("API_TOKEN", "HOST", "PORT", "BATCH_LIMIT"):
        env.pop(k, None)
    return env


def _commands(block: str) -> list[tuple[str, str]]:
    """(command with continuation lines joined, shown output) for every ``$ `` line of a console block."""
    lines, out, i = block.splitlines(), [], 0
    while i < len(lines):
        if not lines[i].startswith("$ "):
            i += 1
            continue
        cmd = [lines[i][2:]]
        i += 1
        while i < len(lines):
            if cmd[-1].rstrip().endswith("\\"):  # a continuation line
                cmd[-1] = cmd[-1].rstrip()[:-1]
                cmd.append(" " + lines[i].strip())
            elif not _complete(" ".join(cmd)):  # a newline inside quotes (python3 -c '…')
                cmd.append("\n" + lines[i])
            else:
                break
            i += 1
        shown = []
        while i < len(lines) and not lines[i].startswith("$ "):
            shown.append(lines[i])
            i += 1
        out.append(("".join(cmd), "\n".join(shown)))
    return out


def _complete(cmd: str) -> bool:
    try:
        shlex.split(cmd)
        return True
    except ValueError:
        return False


def _shell(cmd: str, url: str | None) -> str:
    """The command as this test runs it: the project's programs through this interpreter, the live server's URL."""
    py = shlex.quote(sys.executable)
    cmd = re.sub(r"(^|\|\s*|&&\s*)(?:\.venv/bin/)?eye-alloc\b", lambda m: f"{m.group(1)}{py} -m allocator.cli", cmd)
    cmd = re.sub(r"(^|\s)python3(\s)", lambda m: f"{m.group(1)}{py}{m.group(2)}", cmd)
    cmd = re.sub(r"^((?:[A-Z_]+=\S+\s+)*)make serve$", lambda m: f"{m.group(1)}{py} -m service", cmd)
    if url is not None:
        cmd = cmd.replace("http://127.0.0.1:8000", url).replace("localhost:8000", url)
        cmd = cmd.replace("ws://127.0.0.1:8000", url.replace("http", "ws"))
    return cmd


def _needs_server(block: str) -> bool:
    return "127.0.0.1:8000" in block or "localhost:8000" in block


@pytest.mark.parametrize("page,block", _cases())
def test_doc_example(page, block, tmp_path, request):
    if block == "python":
        code = "".join(body for kind, body, skip, _ in _blocks(page) if kind == "python" and not skip)
        _run_python_blocks(page, tmp_path, request.getfixturevalue("live").url if _needs_server(code) else None)
        return
    url = request.getfixturevalue("live").url if _needs_server(block) else None
    _scratch(tmp_path)
    for cmd, shown in _commands(block):
        run = _shell(cmd, url)
        p = subprocess.run(["bash", "-o", "pipefail", "-c", run], cwd=tmp_path, env=_env(), capture_output=True,
                           text=True, timeout=600)
        got = p.stdout + (p.stderr if p.returncode != 0 or not p.stdout else "")
        if "make serve" in cmd:  # start-up errors go to stderr, exit status 2
            assert p.returncode == 2, p.stderr
            got = p.stderr
        else:
            assert p.returncode == 0, f"{page.name}: `{cmd}` failed ({p.returncode}):\n{p.stderr[-2000:]}"
        if shown.strip():
            ok, why = matches(shown, got)
            assert ok, f"{page.name}: `{cmd}`: {why}\n--- page shows:\n{shown}\n--- got:\n{got}"


def _scratch(tmp_path: Path) -> None:
    """The scratch directory sees the repository's folders that examples read (paths relative to the root)."""
    for name in ("allocator", "tests", "docs", "openapi", "examples"):
        if (ROOT / name).exists():
            (tmp_path / name).symlink_to(ROOT / name)


def _run_python_blocks(page: Path, tmp_path: Path, url: str | None) -> None:
    ns: dict = {"__name__": "__doc_example__"}
    _scratch(tmp_path)
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        for kind, body, skip, line in _blocks(page):
            if kind != "python" or skip:
                continue
            if ">>>" in body:
                test = doctest.DocTestParser().get_doctest(body, ns, page.name, str(page), line)
                runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
                runner.run(test, clear_globs=False)
                assert runner.failures == 0, f"{page.name}:{line}: a doctest failed (see the captured output)"
            else:
                if url is not None:
                    body = body.replace("http://127.0.0.1:8000", url).replace("ws://127.0.0.1:8000", url.replace("http", "ws"))
                exec(compile(body, f"{page.name}:{line}", "exec"), ns)
    finally:
        os.chdir(here)


def test_python_m_doctest_reads_the_readme_as_written():
    """``python -m doctest README.md`` (the whole file, fences and prose included) passes: each example's
    expected output ends before its closing fence."""
    p = subprocess.run([sys.executable, "-m", "doctest", "README.md"], cwd=ROOT, env=_env(), capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stdout[-3000:]
