"""Studies in the browser: the new-study form (a sweep beside a field, the point count and the estimate, problems
beside the axis), the study page (results with confidence intervals, a second metric, the table, verdicts, small
multiples, links both ways), the studies list; and the curve viewer's smoothing, CI band and metric choices."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

from playwright.sync_api import expect
from server_harness import LiveServer, experiment_body

TRACES = (
    "(id) => document.getElementById(id).data.map(t => ({name: t.name, x: t.x, y: t.y, meta: t.meta, e: t.error_y}))"
)


def _studies(server: LiveServer) -> int:
    return server.get("/api/studies").json()["total"]


def _open_form(server: LiveServer, page) -> None:  # noqa: ANN001
    page.goto(f"{server.url}/")
    page.get_by_role("navigation").get_by_role("link", name="New study").click()
    page.get_by_role("heading", name="New study").wait_for()
    page.get_by_label("preset", exact=True).select_option("density")
    page.get_by_label("episodes", exact=True).fill("12")
    page.get_by_label("runs", exact=True).fill("2")
    page.get_by_label("eval every", exact=True).fill("6")
    page.get_by_label("eval starts", exact=True).fill("1")


def test_a_study_from_the_form_to_its_page(server: LiveServer, page) -> None:  # noqa: ANN001
    before = _studies(server)
    _open_form(server, page)
    page.get_by_label("study name").fill("browser sweep")
    counts = page.locator(".study-counts")
    expect(counts).to_contain_text("No field is swept yet")

    page.get_by_role("button", name="Sweep obstacles").click()
    values = page.get_by_label("values of obstacles")
    expect(values).to_be_focused()
    values.fill("0, 5")
    expect(counts).to_contain_text("2 points")
    expect(counts).to_contain_text("8 runs in all")  # from the server's estimate: 2 points x 2 learners x 2 runs
    expect(page.locator(".study-estimate")).to_contain_text(re.compile("No time estimate yet|About"))

    # from-to-step fills a list; a second axis multiplies the points; un-sweeping takes it out again
    noise = page.get_by_role("group", name="noise")
    noise.get_by_role("button", name="Sweep level").click()
    noise.get_by_label("from (level)").fill("0")
    noise.get_by_label("to (level)").fill("0.1")
    noise.get_by_label("step (level)").fill("0.05")
    noise.get_by_role("button", name="Fill").click()
    expect(noise.get_by_label("values of level")).to_have_value("0, 0.05, 0.1")
    expect(counts).to_contain_text("6 points")
    noise.get_by_role("button", name="Stop sweeping level").click()
    expect(counts).to_contain_text("2 points")

    page.get_by_role("button", name="Launch study").click()
    page.wait_for_url(re.compile(r".*/studies/\d+$"))
    study_id = int(page.url.rsplit("/", 1)[1])
    assert _studies(server) == before + 1
    study = server.get(f"/api/studies/{study_id}").json()
    assert study["axes"] == [{"path": "scenario.parameters.obstacles", "values": [0, 5]}]
    assert study["base"]["episodes"] == 12 and study["name"] == "browser sweep"

    # The page follows the study while it trains and draws the result with 95% CI error bars per learner.
    expect(page.locator("h1")).to_contain_text("browser sweep")
    expect(page.locator("#study-progress-h + .progress .progress-text")).to_contain_text("runs 8/8", timeout=120_000)
    page.wait_for_function("() => document.querySelector('#study-chart')?.data?.every(t => t.y.length === 2)")
    traces = page.evaluate(TRACES, "study-chart")
    assert sorted(t["meta"]["learner"] for t in traces) == ["neuroevolution", "rule-based"]
    results = server.get(f"/api/studies/{study_id}/results").json()["rows"]
    for t in traces:
        assert t["x"] == [0, 5] and t["name"].endswith("(n=2)")
        mine = [r for r in results if r["learner"] == t["meta"]["learner"]]
        assert t["y"] == [r["mean"] for r in mine]
        assert t["e"]["array"] == [r["ci95_high"] - r["mean"] for r in mine]
    # The axis is titled in words, not by the setting's path.
    assert page.evaluate("() => document.getElementById('study-chart').layout.xaxis.title.text") == "obstacles"
    # 2 runs a learner: the page says beside the numbers that their intervals say little.
    few = page.locator("#study-results-h ~ div .small-sample")
    expect(few).to_contain_text("Read with care: 2 runs, so its 95% interval rests on 1 degree of freedom")
    expect(few).to_contain_text("point 0, rule-based")
    # Beside the chart, the figure for a paper (drawn by the server) and the table as LaTeX.
    with page.expect_download() as download:
        page.locator(".figure-download", has_text="SVG").click()
    assert download.value.suggested_filename == f"study-{study_id}-final_performance.svg"
    assert ET.parse(download.value.path()).getroot().tag == "{http://www.w3.org/2000/svg}svg"
    with page.expect_download() as download:
        page.locator(".latex-download").click()
    tex = Path(download.value.path()).read_text()
    assert "\\toprule" in tex and "\\bottomrule" in tex and tex.count("\\\\") == 1 + len(results)

    # A second metric: the same chart, the API's success rates.
    page.get_by_label("metric").select_option("success_rate")
    page.wait_for_function("() => document.getElementById('study-chart').dataset.metric === 'success_rate'")
    y_title = page.evaluate("() => document.getElementById('study-chart').layout.yaxis.title.text")
    assert y_title == "success rate"

    # The table, the verdicts, the small multiples.
    expect(page.locator("#study-table tbody tr")).to_have_count(2)
    expect(page.locator("#verdict-table tbody tr")).to_have_count(2)
    expect(page.locator(".verdict-counts")).to_contain_text("neuroevolution against rule-based")
    verdicts = page.locator("#verdict-table .badge").all_inner_texts()
    assert len(verdicts) == 2 and set(verdicts) <= {"exceeds", "matches", "below"}
    multiples = page.locator("#small-multiples figure")
    expect(multiples).to_have_count(2)
    expect(multiples.nth(1).locator("path[data-learner]")).to_have_count(2)
    expect(multiples.nth(1)).to_contain_text("obstacles=5")

    # A point's page links back to its study, and has no cancel or delete of its own.
    multiples.nth(1).get_by_role("link").click()
    page.wait_for_url(re.compile(r".*/experiments/\d+$"))
    link = page.locator(".study-link")
    expect(link).to_contain_text("Point 1 of the study browser sweep")
    expect(page.get_by_role("button", name="Delete")).to_have_count(0)
    link.get_by_role("link", name="browser sweep").click()
    page.wait_for_url(f"{server.url}/studies/{study_id}")

    # The studies list.
    page.get_by_role("navigation").get_by_role("link", name="Studies").click()
    row = page.locator(f"table.studies tr[data-id='{study_id}']")
    expect(row).to_contain_text("obstacles × 2")
    expect(row).not_to_contain_text("scenario.parameters")
    expect(row).to_contain_text("done")


def test_bad_values_are_marked_beside_their_axis_and_nothing_is_created(server: LiveServer, page) -> None:  # noqa: ANN001
    before = _studies(server)
    posts: list[str] = []
    page.on("request", lambda r: posts.append(r.url) if r.method == "POST" and r.url.endswith("/api/studies") else None)
    _open_form(server, page)
    page.get_by_role("button", name="Sweep obstacles").click()
    page.get_by_label("values of obstacles").fill("0, 25")
    axis = page.get_by_role("group", name="Sweep of obstacles")
    expect(axis.locator(".field-error")).to_have_text("25 is out of range; allowed: 0 to 20")  # the page knows
    page.get_by_role("button", name="Launch study").click()
    expect(page.locator(".error-summary")).to_contain_text("Some values are not allowed")
    assert posts == []

    # What only the server knows (a destination outside this arena) comes back beside the axis.
    page.get_by_label("values of obstacles").fill("0, 5")
    # The default name says what the study sweeps, not the value the field holds (15).
    expect(page.get_by_label("study name")).to_have_value(re.compile(r"^density obstacles 0, 5: "))
    destination = page.get_by_role("group", name="destination")
    destination.get_by_role("button", name="Sweep x").click()
    destination.get_by_label("values of x").fill("2.5, 7")
    expect(page.locator(".estimate-problems")).to_contain_text("outside the 5.0 x 5.0 m arena")
    page.get_by_role("button", name="Launch study").click()
    x_axis = destination.get_by_role("group", name="Sweep of x")
    expect(x_axis.locator(".field-error")).to_contain_text("destination: (7.0, 4.55) is outside the 5.0 x 5.0 m arena")
    expect(page.locator(".error-summary")).to_contain_text("axes.1.values.1")
    assert len(posts) == 1 and _studies(server) == before


def test_the_curve_viewer_smooths_shows_a_ci_band_and_any_metric(server: LiveServer, page) -> None:  # noqa: ANN001
    exp = server.create(experiment_body(name="curves", episodes=40, runs=3, eval_every=20))
    server.wait_status(exp["id"], {"done"}, timeout=120)
    requests: list[str] = []
    page.on("request", lambda r: requests.append(r.url) if "/curves" in r.url else None)
    page.goto(f"{server.url}/experiments/{exp['id']}")
    page.wait_for_function("() => document.getElementById('curves-chart')?.data?.length > 0")
    names = [t["name"] for t in page.evaluate(TRACES, "curves-chart") if t["meta"]["role"] == "mean"]
    assert sorted(names) == ["neuroevolution (3 runs)", "rule-based (3 runs)"]  # the run count in the legend

    page.get_by_label("band").select_option("both")
    page.wait_for_function("() => document.getElementById('curves-chart').data.some(t => t.meta.role === 'ci')")
    roles = sorted(t["meta"]["role"] for t in page.evaluate(TRACES, "curves-chart"))
    assert roles == ["band", "band", "ci", "ci", "mean", "mean"]

    page.get_by_label("smoothing (episodes)").fill("10")
    page.get_by_label("smoothing (episodes)").dispatch_event("change")
    expect(page.locator(".chart-note")).to_contain_text("smoothed over 10 episodes")
    assert any("smooth=10" in u for u in requests)
    smoothed = server.get(f"/api/experiments/{exp['id']}/curves", params={"smooth": 10}).json()
    mean = next(t for t in page.evaluate(TRACES, "curves-chart") if t["meta"]["role"] == "mean")
    curve = next(c for c in smoothed["learners"] if mean["name"].startswith(c["learner"]))
    assert mean["y"] == curve["mean"]

    page.get_by_label("show", exact=True).select_option("spl")
    page.wait_for_function("() => document.getElementById('curves-chart').layout.yaxis.title.text.startsWith('SPL')")
    assert any("metric=spl" in u for u in requests)
