"""The paper's figures on the New study page: each trained figure of `evonav reproduce` launches as a study with
the paper's settings at the scale asked; a scale the server refuses says why and launches nothing."""

from __future__ import annotations

import re

from playwright.sync_api import expect
from server_harness import LiveServer


def _open(server: LiveServer, page) -> None:  # noqa: ANN001
    page.goto(f"{server.url}/")
    page.get_by_role("navigation").get_by_role("link", name="New study").click()
    page.get_by_role("heading", name="New study").wait_for()
    page.get_by_text("The paper's figures: launch one as a study").click()


def test_a_papers_figure_launches_as_its_study(server: LiveServer, page) -> None:  # noqa: ANN001
    _open(server, page)
    items = server.get("/api/reproduction").json()
    trained = [i["name"] for i in items if i["study"]]
    for name in trained:
        expect(page.get_by_role("button", name=f"Launch {name}", exact=True)).to_be_visible()
    page.get_by_label("runs per learner").fill("2")
    page.get_by_label("episodes per run").fill("4")
    page.get_by_role("button", name="Launch fig6", exact=True).click()
    page.wait_for_url(re.compile(r".*/studies/\d+$"))
    study_id = int(page.url.rsplit("/", 1)[1])
    study = server.get(f"/api/studies/{study_id}").json()
    (fig6,) = [i for i in items if i["name"] == "fig6"]
    assert study["name"] == fig6["study"]["name"] == "figure 6: no obstacles"
    assert [learner["kind"] for learner in study["base"]["learners"]] == ["random", "rule-based", "neuroevolution"]
    assert (study["base"]["runs"], study["base"]["episodes"]) == (2, 4)


def test_a_refused_scale_says_why_and_launches_nothing(server: LiveServer, page) -> None:  # noqa: ANN001
    before = server.get("/api/studies").json()["total"]
    _open(server, page)
    page.get_by_label("runs per learner").fill("0")
    page.get_by_role("button", name="Launch fig8", exact=True).click()
    expect(page.locator(".paper-figures .field-error")).to_contain_text("runs")
    assert server.get("/api/studies").json()["total"] == before
