"""Stages in the browser: the launch form adds and removes stages (a problem in a stage shows on that stage), the
experiment page lists them and draws their boundaries on the learning curves, and a staged experiment launches
its transfer comparison, whose report shows on the study page."""

from __future__ import annotations

from playwright.sync_api import expect
from server_harness import LiveServer


def test_a_staged_experiment_from_the_form_to_its_transfer_report(server: LiveServer, page) -> None:  # noqa: ANN001
    page.goto(f"{server.url}/new")
    page.get_by_label("preset", exact=True).select_option("no-obstacles")
    page.get_by_label("episodes", exact=True).fill("6")
    page.get_by_label("runs", exact=True).fill("2")
    page.get_by_label("eval every", exact=True).fill("0")
    page.get_by_role("button", name="Add a stage").click()
    page.get_by_role("button", name="Add a stage").click()
    expect(page.get_by_role("group", name="Stage 3")).to_be_visible()
    page.get_by_role("group", name="Stage 3").get_by_role("button", name="Remove stage").click()
    expect(page.get_by_role("group", name="Stage 3")).to_have_count(0)
    stage = page.get_by_role("group", name="Stage 2")
    stage.get_by_label("preset").select_option("dense")
    stage.get_by_label("platform").select_option("pioneer-3dx")

    # A problem only the server sees, in stage 2: shown on stage 2, naming its field; nothing is created.
    stage.get_by_label("episodes").fill("0")
    page.get_by_role("button", name="Launch experiment").click()
    expect(stage.locator(".field-error").first).to_contain_text("episodes: Input should be greater than or equal to 1")
    expect(page.locator(".error-summary")).to_contain_text("stages.1.episodes")

    stage.get_by_label("episodes").fill("6")
    page.get_by_role("button", name="Launch experiment").click()
    page.wait_for_url(f"{server.url}/experiments/*")
    experiment_id = int(page.url.rsplit("/", 1)[1])
    server.wait_status(experiment_id, {"done"}, timeout=90)
    config = server.experiment(experiment_id)["config"]
    assert [(s["first_episode"], s["scenario"]["platform"]) for s in config["stages"]] == [
        (0, "compact"),
        (6, "pioneer-3dx"),
    ]
    table = page.locator(".stages-table")
    expect(table.locator("tbody tr")).to_have_count(2)
    expect(table).to_contain_text("pioneer-3dx")
    chart = page.locator("#curves-chart")
    chart.locator(".main-svg").first.wait_for()
    page.wait_for_function("() => (document.getElementById('curves-chart').layout?.shapes ?? []).length === 1")
    assert page.evaluate("() => document.getElementById('curves-chart').layout.shapes[0].x0") == 5.5

    page.get_by_role("button", name="Compare with learning from scratch").click()
    page.wait_for_url(f"{server.url}/studies/*")
    study_id = int(page.url.rsplit("/", 1)[1])
    study = server.get(f"/api/studies/{study_id}").json()
    for point in study["points"]:
        server.wait_status(point["experiment_id"], {"done"}, timeout=90)
    report = page.locator("#transfer-table")
    expect(report).to_contain_text("final performance in the target world", timeout=20_000)
    expect(report).to_contain_text("episodes to the threshold")
    # What the numbers rest on is said beside them; a threshold that means nothing is shown as such.
    expect(page.locator("#transfer-h ~ div .small-sample")).to_contain_text("2 runs, so its 95% interval")
    api = server.get(f"/api/studies/{study_id}/transfer").json()["learners"]
    if any(r["threshold"].get("meaningful") is False for r in api):
        expect(report).to_contain_text("not meaningful: learning from scratch is not shown")


def test_a_transfer_preset_fills_both_stages_and_launches_as_a_comparison(server: LiveServer, page) -> None:  # noqa: ANN001
    page.goto(f"{server.url}/new")
    page.get_by_label("or fill both stages with one of the follow-up's transfers").select_option("noise")
    page.get_by_role("button", name="Use", exact=True).click()
    stage = page.get_by_role("group", name="Stage 2")
    expect(stage.get_by_label("preset")).to_have_value("dense")
    expect(stage.get_by_label("noise level")).to_have_value("0.1")
    expect(page.get_by_label("preset", exact=True).first).to_have_value("dense")
    page.get_by_label("episodes", exact=True).first.fill("4")
    stage.get_by_label("episodes").fill("4")
    page.get_by_label("runs", exact=True).fill("1")
    page.get_by_role("button", name="Launch as a transfer comparison").click()
    page.wait_for_url(f"{server.url}/studies/*")
    study = server.get(f"/api/studies/{int(page.url.rsplit('/', 1)[1])}").json()
    staged, scratch = study["axes"][0]["values"]
    target = {"preset": "dense", "parameters": {}, "noise": {"level": 0.1}}
    assert staged[0]["scenario"]["preset"] == "dense" and "noise" not in staged[0]["scenario"]
    assert staged[1]["scenario"] == target and staged[1]["episodes"] == 4
    assert scratch == [{"episodes": 8, "scenario": target}]
    expect(page.locator("#transfer-h")).to_be_visible()
