"""The whole path a user takes: open the dashboard, choose a preset, change parameters, launch, watch the
progress bar move, see one trace group per learner, switch views, download a network and load it, re-run."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from gates import Gate
from server_harness import LiveServer

from learners.algorithms import network_file

# The chart draws at most POINTS buckets a learner (web/panels/curves.js): fewer episodes than that, every one.
# The runs are held in flight halfway (the module's gate) until the page has shown them there: the harness's 2
# workers train 2 of the 4 runs, held at HOLD, the other 2 queued, so the bar shows exactly HELD_FRACTION.
EPISODES = 200
POINTS = 400
HOLD = EPISODES // 2
HELD_FRACTION = 2 * HOLD / (4 * EPISODES)
LEARNERS = {"neuroevolution", "rule-based"}

# Every fraction the progress bar shows, recorded in the page as it changes.
RECORD_PROGRESS = """() => {
  const bar = document.querySelector("section[aria-labelledby=progress-h] progress");
  window.fractions = [Number(bar.dataset.fraction ?? 0)];
  new MutationObserver(() => window.fractions.push(Number(bar.dataset.fraction)))
    .observe(bar, { attributes: true, attributeFilter: ["data-fraction"] });
}"""
TRACES = """(id) => document.getElementById(id).data.map(t => ({
  group: t.legendgroup, role: t.meta.role, n: t.x.filter(x => x !== null).length, x: t.x.slice(0, 3)
}))"""


def test_launch_watch_and_download(server: LiveServer, module_gate: Gate, page, tmp_path: Path) -> None:  # noqa: ANN001
    with module_gate.holding(HOLD):  # every run held halfway until the page has shown it there
        page.goto(server.url)
        page.get_by_text("No experiments yet.").wait_for()
        page.get_by_role("navigation").get_by_role("link", name="New experiment").click()
        page.wait_for_url(f"{server.url}/new")

        page.get_by_label("preset", exact=True).select_option("no-obstacles")
        page.get_by_label("name", exact=True).fill("browser: no-obstacles with noise")
        page.get_by_label("episodes", exact=True).fill(str(EPISODES))
        page.get_by_label("runs", exact=True).fill("2")
        page.get_by_label("eval every", exact=True).fill("50")
        page.get_by_label("eval starts", exact=True).fill("2")
        page.get_by_role("group", name="noise").get_by_label("level", exact=True).fill("0.05")
        page.get_by_role("group", name="Learner 1: neuroevolution").get_by_label("epsilon", exact=True).fill("0.2")
        page.get_by_role("button", name="Launch experiment").click()

        page.wait_for_url(re.compile(r"/experiments/\d+$"))
        experiment_id = int(page.url.rsplit("/", 1)[1])
        page.locator("section[aria-labelledby=progress-h] progress").wait_for()
        page.evaluate(RECORD_PROGRESS)
        module_gate.wait_held(HOLD, count=2)
        page.wait_for_function(f"() => window.fractions.includes({HELD_FRACTION})")  # the page has seen them held
    status = "() => document.querySelector('#main .page-head .badge').textContent"
    page.wait_for_function(f"{status} === 'done'", timeout=180_000)
    fractions = page.evaluate("() => window.fractions")
    assert HELD_FRACTION in fractions, f"the progress bar never showed the runs in progress: {fractions}"
    assert fractions == sorted(fractions) and fractions[-1] == 1, fractions

    # What the form sent is what the experiment runs.
    config = server.experiment(experiment_id)["config"]
    assert config["scenario_request"] == {"preset": "no-obstacles", "parameters": {}, "noise": {"level": 0.05}}
    assert config["episodes"] == EPISODES and config["runs"] == 2
    assert next(le for le in config["learners"] if le["kind"] == "neuroevolution")["params"]["epsilon"] == 0.2

    # One trace group per learner: a mean line and its band, every episode drawn once the runs are done.
    page.wait_for_function(
        f"() => document.getElementById('curves-chart').data?.filter(t => t.meta.role === 'mean')"
        f".every(t => t.x.length === {min(POINTS, EPISODES)})"
    )
    traces = page.evaluate(TRACES, "curves-chart")
    assert {t["group"] for t in traces} == LEARNERS
    assert sorted((t["group"], t["role"]) for t in traces) == sorted((g, r) for g in LEARNERS for r in ("band", "mean"))
    layout = page.evaluate("() => document.getElementById('curves-chart').layout")
    assert layout["xaxis"]["title"]["text"] == "episode"
    assert layout["yaxis"]["title"]["text"] == "performance (equation 1)"

    # Per-run lines on demand, and the greedy evaluation as a second view.
    page.get_by_label("Show each run").check()
    page.wait_for_function("() => document.getElementById('curves-chart').data.some(t => t.meta.role === 'runs')")
    runs = [t for t in page.evaluate(TRACES, "curves-chart") if t["role"] == "runs"]
    assert {t["group"] for t in runs} == LEARNERS and all(t["n"] == 2 * min(POINTS, EPISODES) for t in runs)
    page.get_by_label("Greedy evaluation").check()
    page.wait_for_function("() => document.getElementById('curves-chart').dataset.view === 'evaluation'")
    evaluations = [t for t in page.evaluate(TRACES, "curves-chart") if t["role"] == "mean"]
    assert {t["group"] for t in evaluations} == LEARNERS
    assert all(t["x"][:2] == [50, 100] for t in evaluations), evaluations

    # The runs table: every run done, with a final performance; networks for the learner that has one.
    rows = page.locator("table.runs tbody tr")
    assert rows.count() == 4
    assert page.locator("table.runs .badge", has_text="done").count() == 4
    json_link = page.get_by_role("link", name="Download the network of neuroevolution run 0 as JSON")
    with page.expect_download() as info:
        json_link.click()
    saved = tmp_path / info.value.suggested_filename
    info.value.save_as(saved)
    with page.expect_download() as info:
        page.get_by_role("link", name="Download the network of neuroevolution run 0 as ONNX").click()
    saved_onnx = tmp_path / info.value.suggested_filename
    info.value.save_as(saved_onnx)
    net = network_file.load(saved)
    assert saved.suffix == ".json" and net.provenance.learner == "neuroevolution"
    assert net.provenance.episodes == EPISODES
    onnx = network_file.load(saved_onnx)
    for a, b in zip(net.weights, onnx.weights, strict=True):
        assert np.allclose(a.kernel, b.kernel, atol=1e-6) and np.allclose(a.bias, b.bias, atol=1e-6)

    # A deep link reloads to the same drawn page.
    page.reload()
    page.wait_for_function("() => document.getElementById('curves-chart')?.data?.length > 0")

    # Re-run with changes: the form comes filled from this experiment; one change, the rest as it was.
    page.get_by_role("link", name="Re-run with changes").click()
    page.wait_for_url(f"{server.url}/new?from={experiment_id}")
    assert page.get_by_role("group", name="noise").get_by_label("level", exact=True).input_value() == "0.05"
    assert page.get_by_label("episodes", exact=True).input_value() == str(EPISODES)
    page.get_by_label("runs", exact=True).fill("1")
    page.get_by_role("button", name="Launch experiment").click()
    page.wait_for_url(re.compile(r"/experiments/\d+$"))
    rerun = server.experiment(int(page.url.rsplit("/", 1)[1]))
    assert rerun["name"] == "browser: no-obstacles with noise (re-run)" and rerun["runs"] == 1
    assert rerun["config"]["scenario"] == config["scenario"]
    assert rerun["config"]["learners"] == config["learners"]
    server.post(f"/api/experiments/{rerun['id']}/cancel")
