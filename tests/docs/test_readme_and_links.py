"""The README and docs/: every relative link resolves inside the repository, and every example on the
README's front page reproduces (library doctest, the HTTP call through the app, the compare command)."""

from __future__ import annotations

import doctest
import re
import shlex
import subprocess
import sys
import warnings
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
PAGES = [README, *sorted((ROOT / "docs").glob("*.md"))]
_LINK = re.compile(r"(?<!\!)\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)|!\[[^\]]*\]\(([^)\s]+)\)")
_FENCE = re.compile(r"^```([a-z]*)\n(.*?)^```", re.M | re.S)


def _links(path: Path) -> list[str]:
    text = _FENCE.sub("", path.read_text(encoding="utf-8"))  # links inside code blocks are not links
    return [a or b for a, b in _LINK.findall(text)]


def _anchors(path: Path) -> set[str]:
    out = set()
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("#"):
            title = line.lstrip("#").strip().lower()
            out.add(re.sub(r"[^\w\- ]", "", title).replace(" ", "-"))
    return out


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves_inside_the_repository(page):
    bad = []
    for link in _links(page):
        parts = urlsplit(link)
        if parts.scheme or parts.netloc:  # absolute URLs (http://127.0.0.1:8000/docs) are not files
            continue
        target = (page.parent / unquote(parts.path)).resolve() if parts.path else page
        if ROOT not in target.parents and target != ROOT:
            bad.append(f"{link}: outside the repository")
        elif not target.exists():
            bad.append(f"{link}: no such file {target.relative_to(ROOT)}")
        elif parts.fragment and target.suffix == ".md" and parts.fragment not in _anchors(target):
            bad.append(f"{link}: no heading #{parts.fragment} in {target.relative_to(ROOT)}")
    assert not bad, f"{page.relative_to(ROOT)}: " + "; ".join(bad)


def test_no_page_points_to_files_outside_the_project():
    for page in PAGES:
        text = page.read_text(encoding="utf-8")
        assert "eye-geometry.md" not in text and "/work/" not in text, page


def test_readme_starts_with_the_two_commands():
    lines = README.read_text(encoding="utf-8").splitlines()
    first_block = lines[lines.index("```sh") + 1: lines.index("```sh") + 3]
    assert [ln.split()[:2] for ln in first_block] == [["make", "serve"], ["make", "test"]]
    assert lines.index("```sh") <= 3


def _blocks(lang: str) -> list[str]:
    return [body for kind, body in _FENCE.findall(README.read_text(encoding="utf-8")) if kind == lang]


def test_readme_library_example_reproduces():
    (block,) = _blocks("python")
    test = doctest.DocTestParser().get_doctest(block, {}, "README.md", str(README), 0)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    runner.run(test)
    assert runner.failures == 0 and runner.tries >= 4


def _console(block: str) -> tuple[str, str]:
    """(command with continuation lines joined, expected output) of a ``$ ...`` console block."""
    lines = block.splitlines()
    cmd, i = [lines[0].removeprefix("$ ")], 1
    while cmd[-1].endswith("\\"):
        cmd[-1] = cmd[-1][:-1]
        cmd.append(lines[i].strip())
        i += 1
    return " ".join(cmd), "\n".join(lines[i:])


def test_readme_http_example_reproduces():
    from service.app import create_app
    from service.settings import Settings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from fastapi.testclient import TestClient

    (block,) = [b for b in _blocks("console") if "curl" in b]
    cmd, expected = _console(block)
    curl, _, pipe = cmd.partition(" | ")
    words = shlex.split(curl)
    url = words[words.index("-X") + 2]
    body = words[words.index("-d") + 1]
    assert url.startswith("http://127.0.0.1:8000/")
    client = TestClient(create_app(Settings(api_token=None)))
    r = client.post(urlsplit(url).path, content=body, headers={"Content-Type": "application/json"})
    assert r.status_code == 200, r.text
    filt = shlex.split(pipe)
    assert filt[:2] == ["python3", "-c"]
    out = subprocess.run([sys.executable, "-c", filt[2]], input=r.text, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == expected.strip()


def test_readme_compare_example_reproduces(tmp_path):
    (block,) = [b for b in _blocks("console") if "eye-alloc compare" in b]
    cmd, expected = _console(block)
    first, _, then = cmd.partition(" && ")
    words = shlex.split(first)
    assert words[0] == ".venv/bin/eye-alloc"
    p = subprocess.run([sys.executable, "-m", "allocator.cli", *words[1:]], cwd=tmp_path, capture_output=True,
                       text=True, timeout=600, env={**__import__("os").environ, "PYTHONPATH": str(ROOT)})
    assert p.returncode == 0, p.stderr
    assert shlex.split(then)[0] == "ls"
    listed = sorted(f.name for f in (tmp_path / shlex.split(then)[1]).iterdir())
    assert listed == expected.split()
