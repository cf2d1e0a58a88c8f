"""Staged experiments through the real service: a run that changes world and platform between stages, end to
end; a first stage started from a stored experiment's networks; a transfer comparison; and the 422s/404s."""

from __future__ import annotations

import json

import numpy as np
import pytest
from server_harness import LiveServer, experiment_body

from learners.analysis.experiment import run_seed
from learners.analysis.statistics import final_window
from learners.running.events import CurvePoints
from learners.running.stages import RunStage
from learners.running.training import RunSpec, execute

STAGES = [
    {"episodes": 12, "scenario": {"preset": "density", "parameters": {"obstacles": 3}}},
    {"episodes": 10, "scenario": {"preset": "dense", "platform": "pioneer-3dx"}, "fitness": "re-evaluate"},
]
LEARNERS = [{"kind": "neuroevolution", "params": {"population": 4}}, {"kind": "policy-gradient"}]


def staged_body(**fields) -> dict:
    body = experiment_body(name="staged", learners=LEARNERS, stages=STAGES, eval_every=5)
    del body["scenario"], body["episodes"]
    return body | fields


def direct(config: dict, label: str, run: int, initial_network: dict | None = None) -> list[float]:
    """What execute() gives for run `run` of learner `label`, outside the service."""
    le = next(x for x in config["learners"] if x["label"] == label)
    stages = [RunStage(episodes=st["episodes"], scenario=st["scenario"], fitness=st["fitness"])
              for st in config["stages"]]  # fmt: skip
    params = le["params"] | ({"initial_network": initial_network} if initial_network else {})
    spec = RunSpec(learner=le["kind"], learner_params=params, scenario=stages[0].scenario,
                   episodes=sum(st.episodes for st in stages), seed=run_seed(config["seed"], run),
                   eval_every=config["eval_every"], eval_starts=config["eval_starts"], stages=stages)  # fmt: skip
    events: list = []
    execute(spec, events.append)
    return [p.objective for e in events if isinstance(e, CurvePoints) for p in e.points]


@pytest.fixture(scope="module")
def staged(shared_server: LiveServer) -> dict:
    created = shared_server.create(staged_body())
    return shared_server.wait_status(created["id"], {"done", "failed"}, timeout=120)


def test_a_staged_experiment_trains_every_stage_with_episodes_numbered_across_them(shared_server, staged) -> None:
    assert staged["status"] == "done", shared_server.runs(staged["id"])
    config = staged["config"]
    assert staged["episodes"] == 22 and staged["preset"] == "dense"
    assert [(s["index"], s["first_episode"], s["episodes"]) for s in config["stages"]] == [(0, 0, 12), (1, 12, 10)]
    assert config["stages"][1]["scenario"]["platform"] == "pioneer-3dx"
    assert config["stages"][0]["scenario"]["platform"] == "compact"
    assert config["scenario"] == config["stages"][1]["scenario"]  # the experiment's world: where it ends up
    assert all(r["episodes_done"] == 22 and r["status"] == "done" for r in shared_server.runs(staged["id"]))

    curves = shared_server.get(f"/api/experiments/{staged['id']}/curves", params={"runs": "true"}).json()
    assert [(s["first_episode"], s["preset"]) for s in curves["stages"]] == [(0, "density"), (12, "dense")]
    evaluations = shared_server.get(f"/api/experiments/{staged['id']}/evaluations").json()
    assert evaluations["stages"] == curves["stages"]
    for curve in curves["learners"]:
        assert curve["episode"] == list(range(22))
        run1 = next(rv["values"] for rv in curve["run_values"] if rv["index"] == 1)
        assert run1 == direct(config, curve["learner"], 1)  # the service adds nothing, loses nothing

    listed = shared_server.get("/api/networks", params={"experiment": staged["id"]}).json()["items"]
    assert {n["provenance"]["platform"] for n in listed} == {"pioneer-3dx"}  # trained last on the Pioneer


def test_the_csv_of_a_staged_experiment_says_each_rows_stage(shared_server, staged) -> None:
    for path, params in ((f"/api/experiments/{staged['id']}/curves", {"format": "csv", "runs": "true"}),
                         (f"/api/experiments/{staged['id']}/curves", {"format": "csv", "points": "5"}),
                         (f"/api/experiments/{staged['id']}/evaluations", {"format": "csv"})):  # fmt: skip
        r = shared_server.get(path, params=params)
        assert r.status_code == 200, r.text
        header, *rows = [line.split(",") for line in r.text.strip().splitlines()]
        assert header[:4] == ["learner", "kind", "stage", "episode"]
        assert rows
        for row in rows:
            assert int(row[2]) == (0 if int(row[3]) < 12 else 1), row
    plain = shared_server.create(experiment_body(name="one-world", learners=[{"kind": "random"}], episodes=3, runs=1))
    shared_server.wait_status(plain["id"], {"done"}, timeout=60)
    header = shared_server.get(f"/api/experiments/{plain['id']}/curves", params={"format": "csv"}).text.split("\n")[0]
    assert header.split(",")[:3] == ["learner", "kind", "episode"]  # one scenario: no stage column


def test_an_episode_of_the_second_stage_replays_in_the_second_stages_world(shared_server, staged) -> None:
    run = next(r for r in shared_server.runs(staged["id"]) if r["learner"] == "neuroevolution" and r["index"] == 0)
    curve = shared_server.get(f"/api/experiments/{staged['id']}/curves", params={"runs": "true"}).json()
    values = next(c for c in curve["learners"] if c["learner"] == "neuroevolution")["run_values"][0]["values"]
    for k, stage, platform in ((5, 0, "compact"), (15, 1, "pioneer-3dx")):
        info = shared_server.get(f"/api/runs/{run['id']}/episodes/{k}").json()
        assert info["stage"] == stage
        episode = shared_server.get(f"/api/runs/{run['id']}/episodes/{k}/trajectory.json").json()
        assert episode["platform"] == platform
        assert episode["result"]["objective"] == values[k]  # exactly the trained episode
        assert episode["caption"]["stage"].startswith(f"{stage + 1} of 2")


def test_a_first_stage_starts_from_an_experiments_converged_networks_run_by_run(shared_server, staged) -> None:
    body = staged_body(
        learners=[{"kind": "neuroevolution", "params": {"population": 4}}],
        stages=[{"episodes": 8, "scenario": {"preset": "dense"}, "start": {"experiment": staged["id"]}}],
    )
    created = shared_server.create(body)  # fmt: skip
    assert created["config"]["start"] == {"experiment": staged["id"]}
    done = shared_server.wait_status(created["id"], {"done", "failed"}, timeout=60)
    assert done["status"] == "done"
    sources = shared_server.get("/api/networks", params={"experiment": staged["id"], "learner": "neuroevolution"})
    by_run = {n["run_index"]: n for n in sources.json()["items"]}
    curves = shared_server.get(f"/api/experiments/{done['id']}/curves", params={"runs": "true"}).json()
    for rv in curves["learners"][0]["run_values"]:
        network = shared_server.get(by_run[rv["index"]]["downloads"]["json"]).json()
        assert rv["values"] == direct(done["config"], "neuroevolution", rv["index"], network)  # run r from run r


def test_a_transfer_comparison_reports_both_sides_at_equal_target_episodes(shared_server) -> None:
    body = staged_body(name="transfer", learners=[{"kind": "neuroevolution", "params": {"population": 4}}])
    r = shared_server.post("/api/transfers", json=body)
    assert r.status_code == 201, r.text
    study = r.json()
    assert [p["name"] for p in study["points"]] == ["transfer · staged", "transfer · from scratch"]
    for p in study["points"]:
        shared_server.wait_status(p["experiment_id"], {"done", "failed"}, timeout=90)
    report = shared_server.get(f"/api/studies/{study['id']}/transfer", params={"threshold": 0.5}).json()
    (ne,) = report["learners"]
    assert (ne["target_episodes"], ne["scratch_episodes"], ne["source_episodes"]) == (10, 22, 12)
    scratch = shared_server.experiment(report["scratch_experiment_id"])
    assert scratch["episodes"] == 22 and scratch["config"]["stages"][0]["scenario"]["platform"] == "pioneer-3dx"

    # The staged side's final performance is its runs' last 10% of the target stage, by hand.
    curves = shared_server.get(f"/api/experiments/{report['staged_experiment_id']}/curves", params={"runs": "true"})
    finals = [np.mean(rv["values"][22 - final_window(10) :]) for rv in curves.json()["learners"][0]["run_values"]]
    assert ne["final_performance"]["staged"]["mean"] == pytest.approx(np.mean(finals))
    assert ne["final_performance"]["staged"]["n"] == 2 and ne["threshold"]["fraction"] == 0.5
    initial = [np.mean(rv["values"][12 : 12 + final_window(10)]) for rv in curves.json()["learners"][0]["run_values"]]
    assert ne["initial_performance"]["staged"]["mean"] == pytest.approx(np.mean(initial))
    assert len(ne["curves"]["staged"]["episode"]) == 10 and ne["curves"]["staged"]["episode"][0] == 0
    for side in ("staged", "scratch"):
        assert 0 <= ne["episodes_to_threshold"][side]["reached"] <= 2
        assert ne["compute_to_threshold"]["simulated_s"][side]["mean"] > 0

    other = shared_server.post("/api/studies", json={"name": "plain", "base": experiment_body(episodes=2),
                               "axes": [{"path": "seed", "values": [1, 2]}]}).json()  # fmt: skip
    assert shared_server.get(f"/api/studies/{other['id']}/transfer").status_code == 409
    # The shape of a transfer posted by hand, its from-scratch side shorter than the target stage: not one.
    target = {"episodes": 2, "scenario": STAGES[1]["scenario"]}
    short = shared_server.post(
        "/api/studies",
        json={
            "name": "short",
            "base": staged_body(stages=[target]) | {"runs": 1},
            "axes": [{"path": "stages", "values": [[STAGES[0], {**target, "episodes": 3}], [target]]}],
        },
    )
    assert short.status_code == 201, short.text
    assert shared_server.get(f"/api/studies/{short.json()['id']}/transfer").status_code == 409
    assert shared_server.get("/api/studies/999999/transfer").status_code == 404
    presets = shared_server.get("/api/transfer-presets").json()
    assert [p["name"] for p in presets] == ["obstacles", "noise", "sensors"]


def problems(r) -> dict[str, str]:
    assert r.status_code == 422, r.text
    return {".".join(map(str, p["loc"])): p["msg"] for p in r.json()["detail"]}


@pytest.mark.parametrize(
    ("change", "field", "says"),
    [
        (
            {"stages": [STAGES[0], {"episodes": 5, "scenario": {"preset": "maze"}}]},
            "body.stages.1.scenario.preset",
            "'dense'",
        ),
        (
            {
                "stages": [
                    STAGES[0],
                    {"episodes": 5, "scenario": {"preset": "density", "parameters": {"obstacles": 50}}},
                ]
            },
            "body.stages.1.scenario.parameters.obstacles",
            "allowed: 0 to 20",
        ),
        (
            {"stages": [STAGES[0], {"episodes": 5, "scenario": {"preset": "dense", "platform": "roomba"}}]},
            "body.stages.1.scenario.platform",
            "allowed:",
        ),
        (
            {"stages": [STAGES[0], {"episodes": 0, "scenario": {"preset": "dense"}}]},
            "body.stages.1.episodes",
            "greater than or equal to 1",
        ),
        ({"stages": [STAGES[0], {**STAGES[1], "fitness": "forget"}]}, "body.stages.1.fitness", "'re-evaluate'"),
        (
            {"stages": [STAGES[0], {**STAGES[1], "start": {"experiment": 1}}]},
            "body.stages.1.start",
            "only the first stage",
        ),
        (
            {"stages": [{**STAGES[0], "start": {"experiment": 1, "network": 2}}]},
            "body.stages.0.start",
            "exactly one of network",
        ),
        ({"stages": []}, "body.stages", "at least 1 item"),
        (
            {"stages": [STAGES[0], {"episodes": 999_999, "scenario": {"preset": "dense"}}]},
            "body.stages",
            "at most 5000 episodes",
        ),
        ({"scenario": {"preset": "dense"}}, "body", "stages and scenario given"),
        ({"stages": None}, "body", "scenario and episodes missing"),
    ],
)
def test_bad_stages_are_422s_naming_the_stage_and_field(live_validation: LiveServer, change, field, says) -> None:
    body = {k: v for k, v in (staged_body() | change).items() if v is not None}
    found = problems(live_validation.post("/api/experiments", json=body))
    assert field in found, found
    assert says in found[field], found[field]


def test_a_start_that_does_not_exist_or_does_not_fit_is_a_404_or_a_422(shared_server, staged) -> None:
    def start(start: dict, learners: list = LEARNERS[:1], runs: int = 2):
        stages = [{"episodes": 3, "scenario": {"preset": "dense"}, "start": start}]
        return shared_server.post("/api/experiments", json=staged_body(stages=stages, learners=learners, runs=runs))

    assert start({"experiment": 999_999}).status_code == 404
    assert start({"network": 999_999}).status_code == 404
    pg = start({"experiment": staged["id"]}, learners=[{"kind": "policy-gradient", "label": "neuroevolution"}])
    assert "is a neuroevolution network" in json.dumps(pg.json()) and pg.status_code == 422
    too_many = start({"experiment": staged["id"]}, runs=3)
    assert "no converged network for run 2" in problems(too_many)["body.stages.0.start.experiment"]
    baselines = start({"experiment": staged["id"]}, learners=[{"kind": "rule-based"}])
    assert "drives with a network" in problems(baselines)["body.stages.0.start"]
    network = shared_server.get("/api/networks", params={"experiment": staged["id"], "learner": "policy-gradient"})
    wrong = start({"network": network.json()["items"][0]["id"]})
    assert "learner 'neuroevolution' is a neuroevolution learner" in problems(wrong)["body.stages.0.start.network"]


@pytest.fixture(scope="module")
def live_validation(tmp_path_factory: pytest.TempPathFactory):
    s = LiveServer(tmp_path_factory.mktemp("stage-validation"), workers=1, max_episodes=5000)
    s.start()
    yield s
    s.kill_group()


def test_a_worker_killed_after_a_stage_boundary_resumes_in_the_right_stage_with_the_right_state(
    live_server, gate
) -> None:
    import os
    import signal

    from server_harness import wait_until

    # Checkpoints every 20 episodes (the harness's setting): the boundary is one. The run is held by the test's
    # gate (tests/gates.py) in the second stage, before episode 30, and killed there.
    server = live_server(workers=1, test_gate_dir=gate.hold(30).directory)
    stages = [{"episodes": 20, "scenario": {"preset": "density", "parameters": {"obstacles": 3}}},
              {"episodes": 100, "scenario": {"preset": "dense", "platform": "pioneer-3dx"}}]  # fmt: skip
    exp = server.create(staged_body(learners=LEARNERS[:1], stages=stages, runs=1, eval_every=50))
    (victim,) = gate.wait_held(30)
    wait_until(lambda: server.runs(exp["id"])[0]["checkpoint_episode"] == 20, 30, "the checkpoint at the boundary")
    os.kill(victim, signal.SIGKILL)
    gate.release(30)
    done = server.wait_status(exp["id"], {"done", "failed"}, timeout=120)
    (run,) = server.runs(exp["id"])
    assert done["status"] == "done" and (run["attempts"], run["deaths"]) == (2, 1), run
    curves = server.get(f"/api/experiments/{exp['id']}/curves", params={"runs": "true"}).json()
    resumed = curves["learners"][0]["run_values"][0]["values"]
    assert resumed == direct(done["config"], "neuroevolution", 0)  # as if it had never been killed


def test_a_study_of_a_staged_base_sweeps_whole_stage_lists_only(live_validation: LiveServer) -> None:
    base = {k: v for k, v in staged_body().items() if k != "name"}
    r = live_validation.post("/api/studies", json={"name": "s", "base": base,
                             "axes": [{"path": "scenario.parameters.obstacles", "values": [1, 2]}]})  # fmt: skip
    assert "the base experiment is staged" in problems(r)["body.axes.0.path"]
    r = live_validation.post("/api/studies", json={"name": "s", "base": base,
                             "axes": [{"path": "stages.1.episodes", "values": [1, 2]}]})  # fmt: skip
    assert "the whole list of stages" in problems(r)["body.axes.0.path"]
