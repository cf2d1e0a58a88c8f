"""Honest small samples: every interval the API gives over fewer than 3 runs comes with a warning saying so, and
one of 3 or more runs with none."""

from __future__ import annotations

import pytest
from server_harness import LiveServer, experiment_body, wait_until


@pytest.fixture(scope="module")
def two_and_three(shared_server: LiveServer) -> tuple[LiveServer, int, int]:
    ids = [
        shared_server.create(experiment_body(name=f"{n} runs", episodes=20, runs=n, eval_every=10))["id"]
        for n in (2, 3)
    ]
    for i in ids:
        shared_server.wait_status(i, {"done"}, timeout=120)
    return shared_server, ids[0], ids[1]


def test_curves_and_comparisons_of_two_runs_say_that_their_intervals_say_little(two_and_three) -> None:  # noqa: ANN001
    server, two, three = two_and_three
    warnings = server.get(f"/api/experiments/{two}/curves").json()["warnings"]
    assert len(warnings) == 2 and all("2 runs" in w and "12.71" in w for w in warnings), warnings
    assert {w.split("'s band")[0] for w in warnings} == {"neuroevolution", "rule-based"}
    assert server.get(f"/api/experiments/{three}/curves").json()["warnings"] == []

    compared = server.get("/api/compare", params={"experiments": [two, three]}).json()
    assert len(compared["warnings"]) == 2 and all(f"(#{two})" in w for w in compared["warnings"])


def test_a_studys_results_and_comparison_warn_per_point_and_learner(shared_server: LiveServer) -> None:
    body = {
        "name": "few runs",
        "base": {"scenario": {"preset": "density"}, "episodes": 20, "runs": 2, "seed": 1, "eval_every": 10,
                 "eval_starts": 1, "learners": [{"kind": "rule-based"}, {"kind": "random"}]},
        "axes": [{"path": "scenario.parameters.obstacles", "values": [0, 5]}],
    }  # fmt: skip
    study_id = shared_server.post("/api/studies", json=body).json()["id"]
    wait_until(lambda: shared_server.get(f"/api/studies/{study_id}").json()["status"] == "done", 180, "the study")
    results = shared_server.get(f"/api/studies/{study_id}/results").json()
    assert len(results["warnings"]) == len(results["rows"]) == 4
    assert results["warnings"][0].startswith("point 0, rule-based: 2 runs")
    compared = shared_server.get(f"/api/studies/{study_id}/compare", params={"a": "rule-based", "b": "random"}).json()
    assert len(compared["warnings"]) == 4 and any(w.startswith("point 1, random") for w in compared["warnings"])
