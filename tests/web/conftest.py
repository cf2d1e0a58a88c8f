"""Browser tests: a real server (tests/server/server_harness.py) and Debian's headless Chromium, driven by Playwright.

Without /usr/bin/chromium the tests are skipped, unless EVONAV_REQUIRE_BROWSER=1 (set by .ci/setup.d), which
makes a missing browser an error. A failed test leaves a screenshot of its page in test-artifacts/.
"""

from __future__ import annotations

import os
import re
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "server"))
from browser import browser_missing  # noqa: E402
from gates import Gate  # noqa: E402
from server_harness import LiveServer  # noqa: E402

ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts"


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    missing = browser_missing()
    if missing is None:
        return
    here = Path(__file__).parent
    mine = [item for item in items if here in Path(item.fspath).parents]
    if os.environ.get("EVONAV_REQUIRE_BROWSER") == "1" and mine:
        raise pytest.UsageError(f"EVONAV_REQUIRE_BROWSER=1 but the browser tests cannot run: {missing}")
    for item in mine:
        item.add_marker(pytest.mark.skip(reason=missing))


@pytest.hookimpl(wrapper=True, tryfirst=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo) -> Iterator[None]:
    report = yield
    setattr(item, f"report_{report.when}", report)
    return report


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory, module_gate: Gate) -> Iterator[LiveServer]:
    live = LiveServer(tmp_path_factory.mktemp("web"), test_gate_dir=module_gate.directory)
    live.start()
    yield live
    live.kill_group()


@pytest.fixture
def page(browser: object, request: pytest.FixtureRequest) -> Iterator[object]:
    """A fresh page; JavaScript errors fail the test, and a failed test leaves a screenshot."""
    context = browser.new_context(accept_downloads=True, viewport={"width": 1280, "height": 900})  # type: ignore[attr-defined]
    context.set_default_timeout(15_000)
    pg = context.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    yield pg
    failed = getattr(request.node, "report_call", None)
    if failed is not None and failed.failed:
        ARTIFACTS.mkdir(exist_ok=True)
        name = re.sub(r"[^A-Za-z0-9_.-]+", "_", request.node.nodeid)
        pg.screenshot(path=str(ARTIFACTS / f"{name}.png"), full_page=True)
    context.close()
    assert not errors, f"JavaScript errors on the page: {errors}"
