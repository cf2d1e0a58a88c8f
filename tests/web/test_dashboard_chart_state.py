"""A learning curve reads at first sight (smoothing on by default, the axis fitted to the means, a note when an
interval rests on few runs), and its settings live in the URL, so a reloaded or shared link draws the same chart."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from urllib.parse import parse_qs, urlsplit

from playwright.sync_api import expect
from server_harness import LiveServer, experiment_body

TRACES = "(id) => document.getElementById(id).data.map(t => ({y: t.y, meta: t.meta, visible: t.visible ?? true}))"
DRAWS = "(id) => Number(document.getElementById(id)?.dataset.draws ?? 0)"


def query(page) -> dict[str, list[str]]:  # noqa: ANN001
    return parse_qs(urlsplit(page.url).query)


def redrawn(page, after: int) -> None:  # noqa: ANN001
    page.wait_for_function(f"() => Number(document.getElementById('curves-chart')?.dataset.draws ?? 0) > {after}")


def test_a_curve_is_smoothed_fitted_and_its_settings_survive_a_reload(server: LiveServer, page) -> None:  # noqa: ANN001
    exp = server.create(experiment_body(name="chart state", episodes=100, runs=2, eval_every=50))
    server.wait_status(exp["id"], {"done"}, timeout=120)
    requests: list[str] = []
    page.on("request", lambda r: requests.append(r.url) if "/curves" in r.url else None)
    page.goto(f"{server.url}/experiments/{exp['id']}")
    page.wait_for_function("() => document.getElementById('curves-chart')?.data?.length > 0")

    # Smoothing is on from the start: 2% of the 100-episode run, so 2 episodes, asked of the server.
    smoothing = page.get_by_label("smoothing (episodes)")
    expect(smoothing).to_have_value("2")
    assert any("smooth=2" in u for u in requests), requests
    expect(page.locator(".chart-note")).to_contain_text("smoothed over 2 episodes")
    assert "smooth" not in query(page), "a default is not written into the link"

    # One palette: each learner is drawn in its kind's colour, the one the server's figures use.
    palette = server.get("/api/palette").json()["kinds"]
    colours = page.evaluate(
        "() => Object.fromEntries(document.getElementById('curves-chart').data"
        ".filter(t => t.meta.role === 'mean').map(t => [t.meta.group, t.line.color]))"
    )
    assert colours == {"neuroevolution": palette["neuroevolution"], "rule-based": palette["rule-based"]}
    svg = server.get(f"/api/experiments/{exp['id']}/figures/curves.svg").text
    assert palette["neuroevolution"] in svg and palette["rule-based"] in svg

    # The 95% interval of 2 runs is wide: the axis fits the means, not the band, and the note says why it is wide.
    draws = page.evaluate(DRAWS, "curves-chart")
    page.get_by_label("band").select_option("ci95")
    redrawn(page, draws)
    traces = page.evaluate(TRACES, "curves-chart")
    means = [y for t in traces if t["meta"]["role"] == "mean" for y in t["y"] if y is not None]
    bands = [y for t in traces if t["meta"]["role"] == "ci" for y in t["y"] if y is not None]
    low, high = page.evaluate("() => document.getElementById('curves-chart').layout.yaxis.range")
    span = max(means) - min(means)
    assert low <= min(means) and high >= max(means)
    assert low >= min(means) - 0.2 * span - 1 and high <= max(means) + 0.2 * span + 1, (low, high, means)
    assert min(bands) < low or max(bands) > high, "this case needs a band wider than the means' range"
    expect(page.locator(".chart-note")).to_contain_text("wide because n is small: with 2 runs")
    assert query(page)["band"] == ["ci95"]

    # Every setting goes into the URL: the window, each run's line, and the learners shown (hidden by the legend).
    draws = page.evaluate(DRAWS, "curves-chart")
    smoothing.fill("5")
    smoothing.dispatch_event("change")
    redrawn(page, draws)
    draws = page.evaluate(DRAWS, "curves-chart")
    page.get_by_label("Show each run").check()
    redrawn(page, draws)
    page.locator("#curves-chart .legend .traces", has_text="rule-based").locator(".legendtoggle").click()
    page.wait_for_function("() => new URLSearchParams(location.search).get('learners') === 'neuroevolution'")
    assert query(page)["smooth"] == ["5"] and query(page)["runs"] == ["each"]
    link = page.url

    # The same link, opened afresh, draws the same chart.
    requests.clear()
    page.goto(link)
    page.wait_for_function("() => document.getElementById('curves-chart')?.data?.length > 0")
    expect(page.get_by_label("smoothing (episodes)")).to_have_value("5")
    expect(page.get_by_label("band")).to_have_value("ci95")
    expect(page.get_by_label("Show each run")).to_be_checked()
    assert any("smooth=5" in u and "runs=true" in u for u in requests), requests
    traces = page.evaluate(TRACES, "curves-chart")
    hidden = {t["meta"]["group"] for t in traces if t["visible"] == "legendonly"}
    shown = {t["meta"]["group"] for t in traces if t["visible"] is True}
    assert hidden == {"rule-based"} and shown == {"neuroevolution"}
    assert {t["meta"]["role"] for t in traces} >= {"mean", "ci", "runs"}

    # The figure beside the chart is this chart: its link carries the settings, and the SVG it gives parses.
    with page.expect_download() as download:
        page.locator(".figure-download", has_text="SVG").click()
    saved = download.value
    assert saved.suggested_filename == f"experiment-{exp['id']}-objective.svg"
    assert "smooth=5" in saved.url and "band=ci95" in saved.url and "learners=neuroevolution" in saved.url
    root = ET.parse(saved.path()).getroot()
    assert root.tag == "{http://www.w3.org/2000/svg}svg"
    for fmt in ("PDF", "PNG"):
        href = page.locator(".figure-download", has_text=fmt).get_attribute("href")
        assert server.get(href).status_code == 200, href

    # TensorBoard's exponential smoothing instead: asked of the server, kept in the link, drawn as it answers.
    requests.clear()
    draws = page.evaluate(DRAWS, "curves-chart")
    page.get_by_label("smoothing", exact=True).select_option("ema")
    redrawn(page, draws)
    assert any("ema=0.9" in u and "smooth=" not in u for u in requests), requests
    assert query(page)["ema"] == ["0.9"] and "smooth" not in query(page)
    answer = server.get(f"/api/experiments/{exp['id']}/curves", params={"ema": 0.9, "points": 100}).json()
    mean = next(
        t for t in page.evaluate(TRACES, "curves-chart") if t["meta"]["role"] == "mean" and t["visible"] is True
    )
    assert mean["y"] == next(c["mean"] for c in answer["learners"] if c["learner"] == mean["meta"]["group"])
    expect(page.locator(".chart-note")).to_contain_text("exponential moving average of weight 0.9")

    # A value a link may not ask for falls back to the default instead of breaking the page.
    page.goto(f"{server.url}/experiments/{exp['id']}?smooth=-3&band=wide&metric=nonsense")
    page.wait_for_function("() => document.getElementById('curves-chart')?.data?.length > 0")
    expect(page.get_by_label("smoothing (episodes)")).to_have_value("2")
    expect(page.get_by_label("band")).to_have_value("sd")
    expect(page.get_by_label("show", exact=True)).to_have_value("objective")
