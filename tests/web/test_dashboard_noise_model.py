"""The noise model from the browser: the form's noise group offers how the noise is drawn and applied (the
signals' gains, whether the odometry's accumulates, relative or absolute, the distribution), sends only what was
changed, and the experiment's page says the model it ran with."""

from __future__ import annotations

import re

from server_harness import LiveServer


def test_the_noise_model_is_set_in_the_form_and_shown_on_the_experiment(server: LiveServer, page) -> None:  # noqa: ANN001
    page.goto(f"{server.url}/new")
    page.get_by_label("preset", exact=True).select_option("dense")
    page.get_by_label("name", exact=True).fill("browser: odometry read afresh, uniform")
    page.get_by_label("episodes", exact=True).fill("20")
    page.get_by_label("runs", exact=True).fill("1")
    group = page.get_by_role("group", name="noise")
    group.get_by_label("level", exact=True).fill("0.1")
    group.get_by_label("sonar", exact=True).fill("0")
    accumulates = group.get_by_label("odometry accumulates", exact=True)
    assert accumulates.is_checked()  # the default: dead reckoning
    accumulates.uncheck()
    assert group.get_by_label("relative", exact=True).is_checked()
    group.get_by_label("distribution", exact=True).select_option("uniform")
    page.get_by_role("button", name="Launch experiment").click()

    page.wait_for_url(re.compile(r"/experiments/\d+$"))
    experiment_id = int(page.url.rsplit("/", 1)[1])
    config = server.experiment(experiment_id)["config"]
    assert config["scenario_request"]["noise"] == {
        "level": 0.1, "sonar": 0, "odometry_accumulates": False, "distribution": "uniform"
    }  # fmt: skip
    noise = config["scenario"]["noise"]
    assert (noise["odometry_accumulates"], noise["relative"], noise["distribution"]) == (False, True, "uniform")
    page.get_by_text("10% constant; sonar x0, odometry read afresh each step, uniform", exact=False).first.wait_for(
        timeout=20_000
    )
