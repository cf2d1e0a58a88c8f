"""/api/studies against a real server: every point checked before anything is made, the points as experiments,
results with confidence intervals, comparisons, cancel, delete, fair queueing, and a kill in the middle."""

from __future__ import annotations

import csv
import io
import os
import signal
from collections.abc import Callable
from datetime import datetime
from typing import Any

import pytest
from databases import KINDS
from gates import Gate
from server_harness import LiveServer, experiment_body, pid_alive, wait_until

BASE = {
    "scenario": {"preset": "density"},
    "learners": [{"kind": "rule-based"}, {"kind": "neuroevolution", "label": "ne"}],
    "episodes": 20,
    "runs": 2,
    "seed": 3,
    "eval_every": 10,
    "eval_starts": 2,
}


def study_body(axes: list[dict[str, Any]], **base: Any) -> dict[str, Any]:
    return {"name": "sweep", "base": {**BASE, **base}, "axes": axes}


def obstacles(*values: Any) -> dict[str, Any]:
    return {"path": "scenario.parameters.obstacles", "values": list(values)}


def problems(r: Any) -> dict[tuple, str]:
    assert r.status_code == 422, r.text
    return {tuple(p["loc"]): p["msg"] for p in r.json()["detail"]}


def nothing_created(server: LiveServer) -> None:
    assert server.get("/api/studies").json()["total"] == 0
    assert server.get("/api/experiments").json()["total"] == 0


def wait_study(server: LiveServer, study_id: int, statuses: set[str], timeout: float = 120) -> dict[str, Any]:
    def probe() -> dict[str, Any] | None:
        s = server.get(f"/api/studies/{study_id}").json()
        return s if s["status"] in statuses else None

    return wait_until(probe, timeout, f"study {study_id} to be {statuses}", interval=0.3)


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Any:
    s = LiveServer(tmp_path_factory.mktemp("studies"), max_study_points=6, max_runs=5)
    s.start()
    yield s
    s.kill_group()


# -- every point is checked first ------------------------------------------------------------------------------


def test_bad_values_are_422s_at_the_axis_value_and_nothing_is_created(server: LiveServer) -> None:
    body = study_body([
        obstacles(0, 5, 21, "10", 5),
        {"path": "learners.ne.params.epsilon", "values": [0.1, 2.0, False]},
        {"path": "scenario.platform", "values": ["pioneer-3dx", "rover"]},
    ])  # fmt: skip
    found = problems(server.post("/api/studies", json=body))
    assert found == {
        ("body", "axes", 0, "values", 2): "obstacles: 21 is not an integer from 0 to 20; allowed: 0 to 20",
        ("body", "axes", 0, "values", 3): "obstacles: '10' is not an integer from 0 to 20; allowed: 0 to 20",  # strict
        ("body", "axes", 0, "values", 4): "5 is value 1 already",
        ("body", "axes", 1, "values", 1): "Input should be less than or equal to 1",
        ("body", "axes", 1, "values", 2): "Input should be a valid number",
        ("body", "axes", 2, "values", 1): "platform: unknown platform 'rover'; allowed: compact, pioneer-3dx",
    }
    nothing_created(server)


def test_bad_paths_say_what_is_allowed(server: LiveServer) -> None:
    body = study_body([
        {"path": "scenario.noise.levle", "values": [0.1]},
        {"path": "learners.pg.params.epsilon", "values": [0.1]},
        {"path": "learners.ne.params.epsilonn", "values": [0.1]},
        {"path": "episodes.count", "values": [1]},
        {"path": "name", "values": ["x"]},
        {"path": "scenario.parameters.walls", "values": [1]},
        {"path": "scenario.noise", "values": [{"level": 0.1}]},
        {"path": "scenario.noise.level", "values": [0.1]},
    ])  # fmt: skip
    found = problems(server.post("/api/studies", json=body))
    assert set(found) == {("body", "axes", i, "path") for i in (0, 1, 2, 3, 4, 5, 7)}  # 6 is fine
    assert found[("body", "axes", 0, "path")].startswith("scenario.noise.levle: no such field; allowed:")
    assert "scenario.noise.level" in found[("body", "axes", 0, "path")]
    assert found[("body", "axes", 1, "path")] == (
        "learners.pg.params.epsilon: no learner is labelled 'pg'; allowed: learners.rule-based, learners.ne"
    )
    assert "learners.ne.params.epsilon" in found[("body", "axes", 2, "path")]
    assert found[("body", "axes", 3, "path")] == "episodes.count: episodes is a number; a path ends there"
    assert "cannot be an axis" in found[("body", "axes", 4, "path")]
    assert found[("body", "axes", 5, "path")] == (
        "scenario.parameters.walls: preset 'density' takes no parameter 'walls'; allowed: scenario.parameters.obstacles"
    )
    assert found[("body", "axes", 7, "path")].startswith("scenario.noise.level: sets what axis 6 (scenario.noise)")
    nothing_created(server)


def test_too_many_points_is_a_422_at_the_longest_axis(server: LiveServer) -> None:
    body = study_body([obstacles(0, 5, 10, 15), {"path": "seed", "values": [1, 2]}])  # 8 points; this server: 6
    found = problems(server.post("/api/studies", json=body))
    assert found == {
        ("body", "axes", 0, "values"): "the axes make 8 points (4 x 2); this server runs at most 6 points per "
        "study: shorten this axis (4 values) or another"
    }
    # the schema carries the server's limits, like an experiment's
    found = problems(server.post("/api/studies", json=study_body([obstacles(0)], runs=6)))
    assert found == {("body", "base", "runs"): "Input should be less than or equal to 5"}
    nothing_created(server)


def test_a_combination_that_fails_names_the_point(server: LiveServer) -> None:
    # Each value is fine alone (ramp_start < ramp_end = 100, and 0 < ramp_end); together, 50 >= 20 is not.
    noise = {"kind": "ramp", "level": 0.0, "ramp_to": 0.1, "ramp_start": 0, "ramp_end": 100}
    body = study_body(
        [
            {"path": "scenario.noise.ramp_start", "values": [0, 50]},
            {"path": "scenario.noise.ramp_end", "values": [100, 20]},
        ],
        scenario={"preset": "density", "noise": noise},
    )
    found = problems(server.post("/api/studies", json=body))
    assert found == {
        ("body", "axes"): "point 3 (scenario.noise.ramp_start=50, scenario.noise.ramp_end=20): scenario.noise: a "
        "ramp needs ramp_end > ramp_start"
    }
    nothing_created(server)


def test_a_bad_base_is_located_under_base(server: LiveServer) -> None:
    body = study_body([obstacles(0)], scenario={"preset": "density", "destination": {"x": 9.0, "y": 1.0}})
    found = problems(server.post("/api/studies", json=body))
    assert list(found) == [("body", "base", "scenario", "destination")]
    nothing_created(server)


def test_the_estimate_checks_like_create_and_counts_the_work(server: LiveServer) -> None:
    r = server.post("/api/study-estimate", json=study_body([obstacles(0, 5, 10)]))
    assert r.status_code == 200, r.text
    e = r.json()
    assert (e["points"], e["runs"], e["episodes"], e["workers"]) == (3, 12, 240, 2)
    assert {x["kind"] for x in e["rates"]} == {"rule-based", "neuroevolution"}
    assert list(problems(server.post("/api/study-estimate", json=study_body([obstacles(30)])))) == [
        ("body", "axes", 0, "values", 0)
    ]
    nothing_created(server)


def test_unknown_studies_are_404s(server: LiveServer) -> None:
    for method, path in (("GET", "/api/studies/99"), ("GET", "/api/studies/99/results"),
                         ("POST", "/api/studies/99/cancel"), ("DELETE", "/api/studies/99"),
                         ("GET", "/api/studies/99/compare?a=x&b=y")):  # fmt: skip
        r = server.request(method, path)
        assert r.status_code == 404 and r.json() == {"detail": "no study 99"}, path


# -- a study runs end to end -----------------------------------------------------------------------------------


@pytest.mark.parametrize("server_database", KINDS, indirect=True)
def test_a_study_runs_end_to_end_with_confidence_intervals(live_server: Callable[..., LiveServer]) -> None:
    server = live_server()
    r = server.post("/api/studies", json=study_body([obstacles(0, 5)]))
    assert r.status_code == 201, r.text
    assert r.headers["location"] == f"/api/studies/{r.json()['id']}"
    created = r.json()
    assert created["status"] == "queued" and created["point_count"] == 2
    assert [p["values"] for p in created["points"]] == [
        {"scenario.parameters.obstacles": 0},
        {"scenario.parameters.obstacles": 5},
    ]
    assert created["progress"]["runs_total"] == 8 and created["progress"]["episodes_total"] == 160
    study_id = created["id"]

    # each point is an experiment as any other, which knows its study
    exp = server.experiment(created["points"][1]["experiment_id"])
    assert exp["study"] == {"id": study_id, "name": "sweep", "point": 1, "values": {"scenario.parameters.obstacles": 5}}
    assert exp["name"] == "sweep · obstacles=5" and len(exp["config"]["scenario"]["obstacles"]) == 5
    assert server.get("/api/experiments", params={"study": study_id}).json()["total"] == 2
    assert server.get("/api/experiments", params={"standalone": "true"}).json()["total"] == 0

    done = wait_study(server, study_id, {"done"})
    assert done["progress"]["fraction"] == 1.0 and done["finished_at"]
    assert all(p["status"] == "done" for p in done["points"])

    results = server.get(f"/api/studies/{study_id}/results").json()
    assert results["axes"] == ["scenario.parameters.obstacles"] and results["metric"] == "final_performance"
    assert [(row["point"], row["learner"]) for row in results["rows"]] == [
        (0, "rule-based"), (0, "ne"), (1, "rule-based"), (1, "ne")
    ]  # fmt: skip
    for row in results["rows"]:
        assert row["n"] == row["runs"] == 2
        assert row["ci95_low"] < row["mean"] < row["ci95_high"] or row["sd"] == 0
        assert row["metrics"]["final_performance"]["mean"] == row["mean"]
        for metric in ("success_rate", "collision_time_s", "spl", "greedy_performance", "greedy_success_rate"):
            assert row["metrics"][metric]["n"] == 2, metric
        assert 0 <= row["metrics"]["success_rate"]["mean"] <= 1
    # the mean is the mean of the runs' final performances
    runs = server.runs(done["points"][0]["experiment_id"])
    finals = [r["final_performance"] for r in runs if r["learner"] == "ne"]
    assert results["rows"][1]["mean"] == pytest.approx(sum(finals) / 2)

    success = server.get(f"/api/studies/{study_id}/results", params={"metric": "success_rate"}).json()
    assert [row["mean"] for row in success["rows"]] == [
        row["metrics"]["success_rate"]["mean"] for row in results["rows"]
    ]

    text = server.get(f"/api/studies/{study_id}/results", params={"format": "csv"}).text
    table = list(csv.DictReader(io.StringIO(text)))
    assert [(t["scenario.parameters.obstacles"], t["learner"]) for t in table] == [
        ("0", "rule-based"), ("0", "ne"), ("5", "rule-based"), ("5", "ne")
    ]  # fmt: skip
    assert float(table[1]["mean"]) == pytest.approx(results["rows"][1]["mean"])
    assert float(table[1]["greedy_performance_ci95_low"]) == pytest.approx(
        results["rows"][1]["metrics"]["greedy_performance"]["ci95_low"]
    )

    compared = server.get(f"/api/studies/{study_id}/compare", params={"a": "ne", "b": "rule-based"}).json()
    assert len(compared["rows"]) == 2 and sum(compared["counts"].values()) == 2
    for row in compared["rows"]:
        assert row["difference"] == pytest.approx(row["a"]["mean"] - row["b"]["mean"])
        assert row["verdict"] in ("exceeds", "matches", "below")
        assert (row["verdict"] == "exceeds") == (row["ci95_low"] > 0)
    bad = server.get(f"/api/studies/{study_id}/compare", params={"a": "ne", "b": "random"})
    assert problems(bad) == {("query", "b"): "no learner 'random' in this study; allowed: rule-based, ne"}

    listed = server.get("/api/studies").json()
    assert listed["total"] == 1 and listed["items"][0]["status"] == "done"


def test_point_k_of_two_studies_with_one_seed_meets_the_same_starts(live_server: Callable[..., LiveServer]) -> None:
    server = live_server(workers=1)
    a = server.post("/api/studies", json=study_body([obstacles(0, 5)], episodes=2, runs=2)).json()
    b = server.post("/api/studies", json={**study_body([obstacles(0, 5)], episodes=2, runs=2), "name": "again"}).json()
    for pa, pb in zip(a["points"], b["points"], strict=True):
        seeds_a = {(r["learner"], r["index"]): r["seed"] for r in server.runs(pa["experiment_id"])}
        seeds_b = {(r["learner"], r["index"]): r["seed"] for r in server.runs(pb["experiment_id"])}
        assert seeds_a == seeds_b
        # and run r of every learner shares one seed, as in any experiment
        assert seeds_a[("ne", 1)] == seeds_a[("rule-based", 1)] != seeds_a[("ne", 0)]
    for s in (a, b):
        assert server.post(f"/api/studies/{s['id']}/cancel").status_code == 200


# -- cancel, delete --------------------------------------------------------------------------------------------


def test_cancel_and_delete_work_on_the_whole_study(live_server: Callable[..., LiveServer], gate: Gate) -> None:
    server = live_server(workers=1, test_gate_dir=gate.hold(10).directory)  # the first run is held in flight
    created = server.post("/api/studies", json=study_body([obstacles(0, 5, 10)], episodes=40)).json()
    study_id = created["id"]
    point = created["points"][0]["experiment_id"]
    gate.wait_held(10)
    assert server.experiment(point)["status"] == "running"

    # a point is part of its study: it is not cancelled or deleted alone
    for method, path in (("POST", f"/api/experiments/{point}/cancel"), ("DELETE", f"/api/experiments/{point}")):
        r = server.request(method, path)
        assert r.status_code == 409, r.text
        assert f"point 0 of study {study_id}" in r.json()["detail"]

    r = server.post(f"/api/studies/{study_id}/cancel")
    assert r.status_code == 200 and r.json()["status"] == "cancelled"
    assert {p["status"] for p in r.json()["points"]} == {"cancelled"}
    wait_until(
        lambda: server.get(f"/api/studies/{study_id}").json()["progress"]["runs_running"] == 0, 30, "workers to stop"
    )
    assert server.post(f"/api/studies/{study_id}/cancel").status_code == 200  # again: harmless

    r = server.delete(f"/api/studies/{study_id}")
    assert r.status_code == 204
    assert server.get(f"/api/studies/{study_id}").status_code == 404
    for p in created["points"]:
        assert server.get(f"/api/experiments/{p['experiment_id']}").status_code == 404
    assert server.get("/api/experiments").json()["total"] == 0


def test_cancelling_a_finished_study_changes_nothing(live_server: Callable[..., LiveServer]) -> None:
    server = live_server()
    study_id = server.post("/api/studies", json=study_body([obstacles(0)], episodes=3, runs=1)).json()["id"]
    finished = wait_study(server, study_id, {"done"})
    r = server.post(f"/api/studies/{study_id}/cancel")
    assert r.status_code == 200 and r.json()["status"] == "done"  # what a cancel asks for holds already
    after = server.get(f"/api/studies/{study_id}").json()
    assert after["finished_at"] == finished["finished_at"] and after["points"] == finished["points"]


# -- fair queueing ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("server_database", KINDS, indirect=True)
def test_a_small_experiment_does_not_wait_behind_a_big_study(
    live_server: Callable[..., LiveServer], gate: Gate
) -> None:
    server = live_server(workers=1, test_gate_dir=gate.hold(30).directory)
    big = server.post("/api/studies", json=study_body([obstacles(0, 5)], episodes=60, runs=5)).json()  # 20 runs
    gate.wait_held(30)  # the study's first run, in flight until the experiment below is queued
    small = server.create(experiment_body(learners=[{"kind": "rule-based"}], episodes=5, runs=1))
    gate.release(30)
    # The experiment's one run goes next, as soon as the study's running run ends: not after all 20.
    wait_until(lambda: server.experiment(small["id"])["status"] == "done", 90, "the small experiment to finish")
    server.post(f"/api/studies/{big['id']}/cancel")
    (mine,) = server.runs(small["id"])
    started = datetime.fromisoformat(mine["started_at"])
    study_runs = [r for p in big["points"] for r in server.runs(p["experiment_id"])]
    # Before it: the run that was running when it was posted, and no other.
    before = [r for r in study_runs if r["started_at"] and datetime.fromisoformat(r["started_at"]) < started]
    assert len(before) == 1, sorted(r["started_at"] for r in study_runs if r["started_at"])


def test_a_study_that_would_overfill_the_queue_is_a_429(live_server: Callable[..., LiveServer]) -> None:
    server = live_server(max_queued_runs=10)
    r = server.post("/api/studies", json=study_body([obstacles(0, 5, 10)]))  # 12 runs
    assert r.status_code == 429 and r.headers["retry-after"]
    assert "this study (3 points) adds 12" in r.json()["detail"]
    nothing_created(server)


# -- a killed server -------------------------------------------------------------------------------------------


@pytest.mark.parametrize("server_database", KINDS, indirect=True)
def test_a_study_survives_killed_workers_and_a_killed_server_and_every_episode_is_recorded_once(
    live_server: Callable[..., LiveServer], gate: Gate
) -> None:
    # Runs are held mid-run by the test's gate (tests/gates.py) before episode 50, past their checkpoint at 40.
    server = live_server(test_gate_dir=gate.hold(50).directory)
    episodes = 200
    created = server.post("/api/studies", json=study_body([obstacles(0, 5)], episodes=episodes)).json()
    study_id = created["id"]
    points = [p["experiment_id"] for p in created["points"]]

    def runs() -> list[dict[str, Any]]:
        return [r for e in points for r in server.runs(e)]

    victim, other = gate.wait_held(50, count=2)
    os.kill(victim, signal.SIGKILL)  # a worker dies: its run is resumed from its checkpoint, and held again
    wait_until(lambda: sum(r["deaths"] for r in runs()) == 1, 60, "the death to be noticed")
    (resumed,) = gate.wait_held(50, besides=[victim, other])
    assert server.get(f"/api/studies/{study_id}").json()["status"] == "running"
    server.stop(signal.SIGKILL)  # the server dies with no goodbye, mid-study: its workers notice and exit by themselves
    wait_until(lambda: not any(pid_alive(p) for p in (other, resumed)), 20, "the orphaned workers to exit")
    gate.release(50)
    server.start()
    done = wait_study(server, study_id, {"done"}, timeout=240)
    assert done["progress"]["episodes_done"] == done["progress"]["episodes_total"] == 8 * episodes
    finished = runs()
    assert sum(r["deaths"] for r in finished) == 1
    # 8 runs, one started again after the kill, and the two held when the server died started again after it (a
    # server's death is not the runs' fault: it is no death of theirs).
    assert sum(r["attempts"] for r in finished) == 8 + 1 + 2, finished
    for point in done["points"]:
        curves = server.get(f"/api/experiments/{point['experiment_id']}/curves").json()
        for curve in curves["learners"]:
            assert curve["episode"] == list(range(episodes)) and curve["n"] == [2] * episodes
    results = server.get(f"/api/studies/{study_id}/results").json()
    assert [row["n"] for row in results["rows"]] == [2, 2, 2, 2]
