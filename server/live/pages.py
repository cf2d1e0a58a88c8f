"""The live view's own web files (web/live/): the standalone watch page at /live/ and its ES modules.

Served by this package so the page works with or without the dashboard; the dashboard's experiment page
imports /live/live.js for its live panel. No-cache, like the viewer's page: a browser never runs a module
older than the server it talks to.
"""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import FileResponse, RedirectResponse

from server.assets import web_dir
from server.errors import NotFound

WEB_LIVE = web_dir() / "live"
NO_CACHE = {"Cache-Control": "no-cache"}
MEDIA = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8"}

router = APIRouter(include_in_schema=False)


@router.get("/live")
def live_root() -> RedirectResponse:
    return RedirectResponse("/live/", status_code=307)


@router.get("/live/")
def watch_page() -> FileResponse:
    return FileResponse(WEB_LIVE / "index.html", media_type=MEDIA[".html"], headers=NO_CACHE)


@router.get("/live/{name}")
def live_file(name: str) -> FileResponse:
    path = WEB_LIVE / name
    if "/" in name or path.suffix not in MEDIA or not path.is_file():
        raise NotFound(f"/live/{name}: no such file; the live view serves {', '.join(_files())}")
    return FileResponse(path, media_type=MEDIA[path.suffix], headers=NO_CACHE)


def _files() -> list[str]:
    return sorted(p.name for p in WEB_LIVE.iterdir() if p.suffix in MEDIA)
