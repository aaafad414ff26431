"""/docs and /redoc in a real headless browser (Debian's ``chromium``, driven over the DevTools
protocol): the pages render every operation from local assets only, and a Swagger UI "Try it out" call
returns 200.

Skips, saying why, when no Chromium is installed (``.ci/run`` installs it: ``apt-get install chromium``).
"""

from __future__ import annotations

import itertools
import json
import shutil
import subprocess
import time
from pathlib import Path
from typing import Any

import httpx
import pytest

from .conftest import start_live_server

websockets_sync = pytest.importorskip("websockets.sync.client", reason="websockets (test extra) is not installed")

BROWSER = next((p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p), None)
pytestmark = [
    pytest.mark.skipif(
        BROWSER is None,
        reason="no Chromium on PATH (apt-get install chromium; .ci/run installs it): the browser test cannot run",
    ),
    # One long-lived connection per page, closed with the browser; not a `with` block by design.
    pytest.mark.filterwarnings("ignore:connect\\(\\) must be used as a context manager:DeprecationWarning"),
]
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-extensions", "--disable-dev-shm-usage")


class Page:
    """A minimal DevTools-protocol client for one page target: commands, and the events seen so far."""

    def __init__(self, ws_url: str) -> None:
        self.ws = websockets_sync.connect(ws_url, max_size=None, open_timeout=30)  # closed with the browser
        self.ids = itertools.count(1)
        self.events: list[dict[str, Any]] = []

    def send(self, method: str, **params: Any) -> dict[str, Any]:
        i = next(self.ids)
        self.ws.send(json.dumps({"id": i, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv(timeout=60))
            if msg.get("id") == i:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self.events.append(msg)

    def js(self, expression: str) -> Any:
        r = self.send("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"{expression}: {r['exceptionDetails']}")
        return r["result"].get("value")

    def wait_for(self, expression: str, timeout: float = 90.0) -> Any:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = self.js(expression)
            if value:
                return value
            time.sleep(0.25)
        raise AssertionError(f"timed out after {timeout:g} s waiting for: {expression}")

    def requested_urls(self) -> list[str]:
        return [e["params"]["request"]["url"] for e in self.events if e.get("method") == "Network.requestWillBeSent"]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    s = start_live_server(tmp_path_factory.mktemp("docs-live"), API_TOKEN="")
    yield s
    s.stop()


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    profile = tmp_path_factory.mktemp("chromium-profile")
    log = (profile.parent / "chromium.log").open("wb")
    proc = subprocess.Popen([BROWSER, *FLAGS, f"--user-data-dir={profile}", "--remote-debugging-port=0",
                             "--remote-debugging-address=127.0.0.1", "about:blank"],
                            stdout=log, stderr=subprocess.STDOUT)
    port_file = profile / "DevToolsActivePort"
    deadline = time.monotonic() + 60
    while not (port_file.exists() and port_file.read_text().strip()):
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            pytest.fail(f"chromium did not start (exit {proc.poll()}):\n{Path(log.name).read_text(errors='replace')}")
        time.sleep(0.1)
    port = int(port_file.read_text().split()[0])
    yield f"http://127.0.0.1:{port}"
    proc.terminate()
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def _open(browser: str, url: str) -> Page:
    target = httpx.put(f"{browser}/json/new?about:blank", timeout=30).json()
    page = Page(target["webSocketDebuggerUrl"])
    page.send("Network.enable")
    page.send("Page.enable")
    page.send("Page.navigate", url=url)
    return page


def _operations(server) -> set[tuple[str, str]]:
    spec = httpx.get(f"{server.url}/openapi.json", timeout=30).json()
    return {(m.upper(), p) for p, ops in spec["paths"].items() for m in ops}


def _assert_only_local(page: Page, server) -> None:
    sent = [e["params"] for e in page.events if e.get("method") == "Network.requestWillBeSent"]
    kinds = {p.get("type") for p in sent}
    assert {"Script", "Document"} <= kinds, kinds
    local = (server.url + "/", "data:", "blob:", "about:")
    # Every script, stylesheet, font and API call the page loads comes from the service itself.
    foreign = [(p.get("type"), p["request"]["url"]) for p in sent if not p["request"]["url"].startswith(local)]
    assert not [f for f in foreign if f[0] in ("Script", "Stylesheet", "Font", "XHR", "Fetch", "Document")], foreign
    # Anything else (an image) that tried to leave was stopped by the page's CSP, not fetched.
    blocked = {e["params"]["requestId"] for e in page.events if e.get("method") == "Network.loadingFailed"
               and e["params"].get("blockedReason") == "csp"}
    leaked = [p["request"]["url"] for p in sent if not p["request"]["url"].startswith(local)
              and p["requestId"] not in blocked]
    assert not leaked, f"the page fetched from outside the service: {leaked}"
    stylesheets = [p["request"]["url"] for p in sent if p.get("type") == "Stylesheet"]
    return stylesheets


def test_swagger_ui_lists_every_operation_and_try_it_out_returns_200(server, browser):
    page = _open(browser, f"{server.url}/docs")
    ops = _operations(server)
    page.wait_for(f"document.querySelectorAll('.opblock').length >= {len(ops)}")
    shown = page.js("""[...document.querySelectorAll('.opblock')].map(b => [
        b.querySelector('.opblock-summary-method').textContent.trim(),
        b.querySelector('.opblock-summary-path').getAttribute('data-path')])""")
    assert {tuple(x) for x in shown} == ops
    # Try it out: GET /v1/strategies (no parameters), as a user would click it.
    page.js("""(() => {
        const b = [...document.querySelectorAll('.opblock')].find(
            b => b.querySelector('.opblock-summary-path').getAttribute('data-path') === '/v1/strategies');
        b.querySelector('.opblock-summary-control').click(); return true; })()""")
    page.wait_for("!!document.querySelector('.opblock.is-open .try-out__btn')")
    page.js("document.querySelector('.opblock.is-open .try-out__btn').click(), true")
    page.wait_for("!!document.querySelector('.opblock.is-open .execute')")
    page.js("document.querySelector('.opblock.is-open .execute').click(), true")
    status = page.wait_for("""(() => { const c = document.querySelector(
        '.opblock.is-open .live-responses-table tbody .response-col_status');
        return c ? c.textContent.trim() : null; })()""")
    assert status.startswith("200"), status
    body = page.js("document.querySelector('.opblock.is-open .live-responses-table .microlight, "
                   ".opblock.is-open .live-responses-table pre').textContent")
    assert "nonnegative_qp" in body
    assert _assert_only_local(page, server) == [f"{server.url}/docs-assets/swagger-ui.css"]


def test_redoc_renders_every_operation_from_local_assets(server, browser):
    page = _open(browser, f"{server.url}/redoc")
    ops = _operations(server)
    n = page.wait_for(f"""(() => {{ const n = document.querySelectorAll('[data-section-id^="operation/"]').length;
        return n >= {len(ops)} ? n : 0; }})()""")
    assert n == len(ops)
    text = page.js("document.body.innerText")
    for _, path in ops:
        assert path in text
    _assert_only_local(page, server)
