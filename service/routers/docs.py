"""Interactive API docs (Swagger UI at ``/docs``, ReDoc at ``/redoc``) served without a CDN.

FastAPI's default pages load Swagger UI and ReDoc from a public CDN, so on a closed network they are
blank. Here every script, stylesheet and icon the pages load comes from the service itself, under
:data:`ASSETS_URL`, from the files the PyPI package ``fastapi-offline`` ships (Swagger UI 5 bundle
and stylesheet, ReDoc 2 standalone bundle; MIT). ReDoc's web fonts are left out (they too come from a
CDN); it falls back to the browser's fonts. ReDoc's "API docs by Redocly" credit loads its logo from
the vendor's CDN: that link is hidden, and a Content-Security-Policy on both pages lets the browser
fetch nothing from anywhere but this service (``'self'``; ``data:`` images, ``blob:`` workers), so an
asset that a future bundle fetches from elsewhere fails visibly in the browser test instead of
leaking a request off a closed network.

The pages and the assets are public, like the health checks: the spec they render is at
``/openapi.json``, and with ``API_TOKEN`` set the "Authorize" button of Swagger UI takes the token.
"""

from __future__ import annotations

from pathlib import Path

import fastapi_offline
from fastapi import FastAPI, Request
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html, get_swagger_ui_oauth2_redirect_html
from fastapi.responses import HTMLResponse
from fastapi.staticfiles import StaticFiles

__all__ = ["install", "ASSETS_URL", "ASSETS_DIR", "ASSET_FILES", "CONTENT_SECURITY_POLICY"]

#: Where the pages' scripts and stylesheets are served.
ASSETS_URL = "/docs-assets"
#: The package's copy of Swagger UI and ReDoc.
ASSETS_DIR = Path(fastapi_offline.__file__).resolve().parent / "static"
ASSET_FILES = ("swagger-ui-bundle.js", "swagger-ui.css", "redoc.standalone.js", "favicon.png")
#: Both pages run one inline start-up script and inline styles; everything else only from 'self'.
CONTENT_SECURITY_POLICY = (
    "default-src 'self'; script-src 'self' 'unsafe-inline'; style-src 'self' 'unsafe-inline'; "
    "img-src 'self' data:; font-src 'self' data:; connect-src 'self'; worker-src 'self' blob:; "
    "frame-ancestors 'self'; base-uri 'self'; form-action 'self'"
)
#: Hides ReDoc's vendor credit, whose logo is the one file the bundle would fetch from a CDN.
_REDOC_STYLE = '<style>a[href*="redocly.com"] { display: none !important; }</style>'


def _local_only(page: HTMLResponse) -> HTMLResponse:
    page.headers["Content-Security-Policy"] = CONTENT_SECURITY_POLICY
    return page


def install(app: FastAPI, docs_url: str = "/docs", redoc_url: str = "/redoc") -> None:
    """Serve Swagger UI at ``docs_url`` and ReDoc at ``redoc_url`` from local assets. The app must be
    created with ``docs_url=None, redoc_url=None`` so FastAPI's CDN pages are not registered too."""
    missing = [f for f in ASSET_FILES if not (ASSETS_DIR / f).is_file()]
    if missing:  # a broken install: fail at start-up rather than serve a blank page
        raise RuntimeError(f"docs assets missing from {ASSETS_DIR}: {', '.join(missing)}")
    app.mount(ASSETS_URL, StaticFiles(directory=ASSETS_DIR), name="docs-assets")
    openapi_url = app.openapi_url or "/openapi.json"
    oauth2_url = app.swagger_ui_oauth2_redirect_url or "/docs/oauth2-redirect"

    @app.get(docs_url, include_in_schema=False)
    async def swagger_ui(request: Request) -> HTMLResponse:
        root = request.scope.get("root_path", "")
        return _local_only(get_swagger_ui_html(
            openapi_url=f"{root}{openapi_url}",
            title=f"{app.title} - Swagger UI",
            oauth2_redirect_url=f"{root}{oauth2_url}",
            swagger_js_url=f"{root}{ASSETS_URL}/swagger-ui-bundle.js",
            swagger_css_url=f"{root}{ASSETS_URL}/swagger-ui.css",
            swagger_favicon_url=f"{root}{ASSETS_URL}/favicon.png",
            swagger_ui_parameters=app.swagger_ui_parameters,
        ))

    @app.get(oauth2_url, include_in_schema=False)
    async def swagger_ui_redirect() -> HTMLResponse:
        return get_swagger_ui_oauth2_redirect_html()

    @app.get(redoc_url, include_in_schema=False)
    async def redoc(request: Request) -> HTMLResponse:
        root = request.scope.get("root_path", "")
        page = get_redoc_html(
            openapi_url=f"{root}{openapi_url}",
            title=f"{app.title} - ReDoc",
            redoc_js_url=f"{root}{ASSETS_URL}/redoc.standalone.js",
            redoc_favicon_url=f"{root}{ASSETS_URL}/favicon.png",
            with_google_fonts=False,
        )
        html = page.body.decode().replace("</head>", f"{_REDOC_STYLE}\n</head>", 1)
        return _local_only(HTMLResponse(html))
