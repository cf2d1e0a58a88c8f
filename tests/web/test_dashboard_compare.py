"""The compare page: two experiments' curves on one chart, and final performance against the parameter that
differs between them (here the obstacle count, as in the paper's figure 10)."""

from __future__ import annotations

from playwright.sync_api import expect
from server_harness import LiveServer, experiment_body


def test_compare_draws_two_experiments(server: LiveServer, page) -> None:  # noqa: ANN001
    ids = []
    for obstacles in (5, 0):
        body = experiment_body(
            name=f"density {obstacles}",
            scenario={"preset": "density", "parameters": {"obstacles": obstacles}},
            learners=[{"kind": "random"}, {"kind": "rule-based"}],
            episodes=10,
            runs=2,
            eval_every=5,
            eval_starts=1,
        )
        ids.append(server.create(body)["id"])
    for i in ids:
        server.wait_status(i, {"done"}, timeout=120)

    # Chosen on the experiments page, like a user would.
    page.goto(server.url)
    for i in ids:
        page.locator(f"#pick-{i}").check()
    page.get_by_role("button", name="Compare selected").click()
    page.wait_for_url(f"{server.url}/compare?ids={','.join(map(str, sorted(ids)))}")

    drawn = "['compare-curves', 'compare-final'].every(id => document.getElementById(id)?.data?.length > 0)"
    page.wait_for_function(f"() => {drawn}")
    curves = page.evaluate("() => document.getElementById('compare-curves').data.map(t => t.legendgroup)")
    assert set(curves) == {f"{i}:{learner}" for i in ids for learner in ("random", "rule-based")}
    assert page.get_by_label("parameter (differs between the experiments)").input_value() == "obstacles.count"
    final = page.evaluate("() => document.getElementById('compare-final').data.map(t => [t.name, t.x, t.y.length])")
    assert sorted(final) == [["random (n=2)", [0, 5], 2], ["rule-based (n=2)", [0, 5], 2]]  # runs in the legend
    # error bars: the 95% confidence interval of the mean by default, the API's numbers
    bars = page.evaluate("() => document.getElementById('compare-final').data.map(t => t.error_y.arrayminus)")
    assert all(len(b) == 2 for b in bars)
    xaxis = page.evaluate("() => document.getElementById('compare-final').layout.xaxis.title.text")
    assert xaxis == "obstacles"  # in words, not the setting's path
    expect(page.locator(".small-sample")).to_contain_text("Read with care: 2 runs")  # 2 runs each
    # the curves show any per-episode metric, smoothed, with the run count in the legend
    page.get_by_label("show", exact=True).select_option("reached")
    page.wait_for_function(
        "() => document.getElementById('compare-curves').layout.yaxis.title.text.startsWith('success')"
    )
    names = page.evaluate(
        "() => document.getElementById('compare-curves').data.filter(t => t.meta.role === 'mean').map(t => t.name)"
    )
    assert all(n.endswith("(2 runs)") for n in names) and len(names) == 4
    # The same numbers as the API's, in the table under the chart.
    api = server.get("/api/compare", params={"experiments": ids}).json()
    rule_based_0 = next(f for f in api["experiments"][1]["final"] if f["learner"] == "rule-based")
    row = page.locator("section[aria-labelledby=cmp-final-h] tbody tr", has_text="density 0")
    assert f"{rule_based_0['mean']:.2f} ± {rule_based_0['std']:.2f}" in row.inner_text()
