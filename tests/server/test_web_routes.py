"""The dashboard's files as the server serves them: pages by path, modules revalidated, plotly.js from its wheel."""

from __future__ import annotations

from collections.abc import Iterator
from importlib import resources

import pytest
from server_harness import LiveServer


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    s = LiveServer(tmp_path_factory.mktemp("web-routes"))
    s.start()
    yield s
    s.kill_group()


@pytest.mark.parametrize("path", ["/", "/new", "/new?from=3", "/compare?ids=1,2", "/experiments/12"])
def test_every_page_is_the_shell_and_is_revalidated(server: LiveServer, path: str) -> None:
    r = server.get(path)
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/html")
    assert '<script type="module" src="/web/app.js">' in r.text
    assert r.headers["cache-control"] == "no-cache"


def test_modules_are_served_with_no_cache_and_etags(server: LiveServer) -> None:
    r = server.get("/web/app.js")
    assert r.status_code == 200 and "javascript" in r.headers["content-type"]
    assert r.headers["cache-control"] == "no-cache"
    again = server.get("/web/app.js", headers={"if-none-match": r.headers["etag"]})
    assert again.status_code == 304


def test_plotly_comes_from_the_installed_wheel(server: LiveServer) -> None:
    r = server.get("/vendor/plotly.min.js")
    bundled = resources.files("plotly").joinpath("package_data", "plotly.min.js").read_bytes()
    assert r.status_code == 200 and r.content == bundled
    assert "javascript" in r.headers["content-type"] and "max-age" in r.headers["cache-control"]
    assert server.get("/vendor/plotly.min.js", headers={"if-none-match": r.headers["etag"]}).status_code == 304


@pytest.mark.parametrize("path", ["/experiments/abc", "/nowhere", "/web/missing.js", "/web/../pyproject.toml"])
def test_anything_else_is_a_404(server: LiveServer, path: str) -> None:
    assert server.get(path).status_code == 404


def test_the_api_is_untouched_by_the_pages(server: LiveServer) -> None:
    r = server.get("/api/nowhere")
    assert r.status_code == 404 and r.headers["content-type"] == "application/json"
    paths = server.get("/openapi.json").json()["paths"]
    assert not [p for p in paths if not p.startswith("/api/")]
