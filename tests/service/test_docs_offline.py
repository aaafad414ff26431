"""Offline interactive docs: every script and stylesheet /docs and /redoc load is served by the service."""

from __future__ import annotations

from html.parser import HTMLParser
from urllib.parse import urlsplit

import pytest

from service.routers.docs import ASSETS_URL

from .conftest import make_client


class _Assets(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.urls: list[tuple[str, str]] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if tag == "script" and a.get("src"):
            self.urls.append(("script", a["src"]))
        if tag == "link" and a.get("href"):
            self.urls.append((a.get("rel") or "link", a["href"]))
        if tag == "img" and a.get("src"):
            self.urls.append(("img", a["src"]))


@pytest.fixture(scope="module")
def docs_client():
    return make_client(api_token="secret-for-docs")


@pytest.mark.parametrize("page,needs", [("/docs", {"script", "stylesheet"}), ("/redoc", {"script"})])
def test_every_asset_of_the_page_is_local_and_served(docs_client, page, needs):
    r = docs_client.get(page)
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/html")
    p = _Assets()
    p.feed(r.text)
    assert needs <= {kind for kind, _ in p.urls}, p.urls
    assert "cdn" not in r.text.lower() and "fonts.googleapis" not in r.text
    for kind, url in p.urls:
        parts = urlsplit(url)
        assert not parts.scheme and not parts.netloc, f"{page} loads {url} from elsewhere"
        assert url.startswith(ASSETS_URL + "/"), url
        got = docs_client.get(url)
        assert got.status_code == 200 and len(got.content) > 1000, url
        if kind == "script":
            assert "javascript" in got.headers["content-type"]
        if kind == "stylesheet":
            assert got.headers["content-type"].startswith("text/css")
    assert docs_client.get("/openapi.json").status_code == 200  # the spec the page renders, no token needed


def test_docs_pages_are_not_in_the_spec(docs_client):
    paths = docs_client.get("/openapi.json").json()["paths"]
    assert not any(p.startswith(("/docs", "/redoc", ASSETS_URL)) for p in paths)
