"""/docs renders the API's OpenAPI document in a real browser, with no request leaving the machine."""

from __future__ import annotations

from urllib.parse import urlsplit

from server_harness import LiveServer

METHODS = {"get", "put", "post", "delete", "patch"}


def test_the_api_docs_list_every_operation_offline(server: LiveServer, page: object) -> None:
    requested: list[str] = []
    page.on("request", lambda r: requested.append(r.url))  # type: ignore[attr-defined]
    document = server.get("/openapi.json").json()
    operations = {
        (method.upper(), path) for path, item in document["paths"].items() for method in item if method in METHODS
    }

    page.goto(f"{server.url}/docs")  # type: ignore[attr-defined]
    # Swagger UI draws either the operations or, for a document it cannot read, an error panel in their place.
    page.wait_for_selector(".opblock, .errors-wrapper, .version-pragma", timeout=30_000)  # type: ignore[attr-defined]
    failure = page.locator(".errors-wrapper, .version-pragma")  # type: ignore[attr-defined]
    assert not failure.count(), f"/docs could not render the OpenAPI document: {failure.first.inner_text()}"
    shown = page.eval_on_selector_all(  # type: ignore[attr-defined]
        ".opblock",
        """blocks => blocks.map(b => [
            b.querySelector('.opblock-summary-method').textContent.trim(),
            b.querySelector('.opblock-summary-path').getAttribute('data-path'),
        ])""",
    )
    assert {(m, p) for m, p in shown} == operations
    assert document["openapi"].startswith("3.1"), "the renderer is checked against the version FastAPI writes"

    here = urlsplit(server.url).netloc
    elsewhere = [url for url in requested if urlsplit(url).scheme in ("http", "https") and urlsplit(url).netloc != here]
    assert not elsewhere, f"/docs asked other hosts: {elsewhere}"
    # The operations' panels open: a reader sees a route's parameters and schema, the point of the page.
    page.locator(".opblock-summary", has_text="/api/experiments").first.click()  # type: ignore[attr-defined]
    page.wait_for_selector(".opblock.is-open .opblock-section", timeout=10_000)  # type: ignore[attr-defined]
