"""A server with a token (EVONAV_API_TOKEN): reading needs none; the first refused change asks for it."""

from __future__ import annotations

import re
from collections.abc import Iterator

import pytest
from gates import Gate
from server_harness import LiveServer

HOLD = 10  # the experiment's runs are held in flight there until it is cancelled


@pytest.fixture(scope="module")
def guarded(tmp_path_factory: pytest.TempPathFactory, module_gate: Gate) -> Iterator[LiveServer]:
    live = LiveServer(tmp_path_factory.mktemp("guarded"), api_token="s3cret", test_gate_dir=module_gate.directory)
    live.start()
    yield live
    live.kill_group()


def test_the_dashboard_asks_for_the_token_once(guarded: LiveServer, module_gate: Gate, page) -> None:  # noqa: ANN001
    with module_gate.holding(HOLD):  # still running when it is cancelled
        page.goto(f"{guarded.url}/new")
        page.get_by_label("preset", exact=True).select_option("no-obstacles")
        page.get_by_label("episodes", exact=True).fill("40")
        page.get_by_label("runs", exact=True).fill("1")
        launch = page.get_by_role("button", name="Launch experiment")
        launch.click()
        token = page.get_by_label(re.compile("This server needs a token"))
        token.fill("wrong")
        page.get_by_role("button", name="Use token").click()
        launch.click()
        token.fill("s3cret")  # a wrong token is refused like none
        page.get_by_role("button", name="Use token").click()
        assert guarded.get("/api/experiments").json()["total"] == 0
        launch.click()
        page.wait_for_url(re.compile(r"/experiments/\d+$"))
        assert guarded.get("/api/experiments").json()["total"] == 1
        experiment_id = int(page.url.rsplit("/", 1)[1])
        # The form's two learners, one run each: both trained at once by the harness's 2 workers, and held.
        assert len(guarded.runs(experiment_id)) == 2
        module_gate.wait_held(HOLD, count=2)
        page.once("dialog", lambda d: d.accept())
        page.get_by_role("button", name="Cancel").click()  # the kept token works for the other changes too
        page.locator(".page-head .badge", has_text="cancelled").wait_for()
    runs = guarded.runs(experiment_id)
    assert [(r["status"], r["episodes_done"]) for r in runs] == [("cancelled", HOLD)] * 2, runs
