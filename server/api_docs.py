"""The API's docs at /docs, served from this machine: Swagger UI's files from the fastapi-swagger wheel.

FastAPI's default /docs page loads Swagger UI from a CDN, so it would be blank offline or behind a firewall;
here the same page points at a wheel's copy under /docs/assets (ReDoc, which also comes from a CDN by default,
is not served). The copy must be Swagger UI 5 or later: FastAPI writes OpenAPI 3.1, which Swagger UI 4 refuses
to render ("does not specify a valid version field"). fastapi-swagger follows Swagger UI's releases; only its
files are used here, not its patching of the app, so the page's route and settings stay evonav's.
"""

from __future__ import annotations

from importlib.resources import files

from fastapi import FastAPI
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.responses import HTMLResponse
from fastapi.staticfiles import StaticFiles

ASSETS = "/docs/assets"
SWAGGER_UI = files("fastapi_swagger") / "resources"


def install(app: FastAPI) -> None:
    """Serve /docs (the app must be made with docs_url=None and redoc_url=None)."""
    app.mount(ASSETS, StaticFiles(directory=str(SWAGGER_UI)), name="docs-assets")

    @app.get("/docs", include_in_schema=False)
    def swagger_ui() -> HTMLResponse:
        return get_swagger_ui_html(
            openapi_url=app.openapi_url or "/openapi.json",
            title=f"{app.title} API",
            swagger_js_url=f"{ASSETS}/swagger-ui-bundle.js",
            swagger_css_url=f"{ASSETS}/swagger-ui.css",
            swagger_favicon_url=f"{ASSETS}/favicon-32x32.png",
            # a filter box: a reader finds a route by its path or tag among some forty operations
            swagger_ui_parameters={"filter": True},
        )
