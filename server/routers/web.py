"""The dashboard: web/ served as it is (no build step), its pages by path, plotly.js from the plotly wheel.

web/ is found by server/assets.py: the checkout's own in an editable install, the package data of a wheel.

The pages are one HTML shell; the ES modules route by path, so every page has a URL that can be reloaded or
shared (/experiments/12). Only the pages' own paths get the shell: anything else stays a 404, and nothing here
shadows /api, /docs or a route another module adds. HTML and modules are served with `no-cache` (revalidated
by ETag on every load), so a browser never runs a stale module against a newer API; plotly.js is 4.8 MB and
changes only with the installed wheel, so it may be cached for a day.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from fastapi import APIRouter, FastAPI, Request, Response
from fastapi.responses import FileResponse
from fastapi.staticfiles import StaticFiles
from starlette.types import Scope

from server.assets import web_dir

WEB_DIR = web_dir()
PLOTLY_JS = Path(str(resources.files("plotly").joinpath("package_data", "plotly.min.js")))
PAGES = (
    "/",
    "/new",
    "/compare",
    "/experiments/{experiment_id:int}",
    "/studies",
    "/studies/new",
    "/studies/{study_id:int}",
)
NO_CACHE = {"Cache-Control": "no-cache"}


class _RevalidatedFiles(StaticFiles):
    """web/ with `Cache-Control: no-cache`: a browser asks again each time and gets a 304 while unchanged."""

    async def get_response(self, path: str, scope: Scope) -> Response:
        response = await super().get_response(path, scope)
        response.headers.update(NO_CACHE)
        return response


def _etag(path: Path) -> str:
    stat = path.stat()
    return f'"{stat.st_mtime_ns:x}-{stat.st_size:x}"'


def _shell() -> Response:
    return FileResponse(WEB_DIR / "index.html", media_type="text/html", headers=NO_CACHE)


def _plotly(request: Request) -> Response:
    etag = _etag(PLOTLY_JS)
    headers = {"Cache-Control": "public, max-age=86400", "ETag": etag}
    if request.headers.get("if-none-match") == etag:
        return Response(status_code=304, headers=headers)
    return FileResponse(PLOTLY_JS, media_type="text/javascript", headers=headers)


def install(app: FastAPI) -> None:
    """Serve the dashboard's pages, web/ under /web and plotly.js under /vendor."""
    router = APIRouter(include_in_schema=False)
    for page in PAGES:
        router.add_api_route(page, _shell, methods=["GET", "HEAD"])
    router.add_api_route("/vendor/plotly.min.js", _plotly, methods=["GET", "HEAD"])
    app.include_router(router)
    app.mount("/web", _RevalidatedFiles(directory=WEB_DIR), name="web")
