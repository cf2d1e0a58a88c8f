"""Workers and servers that die: runs resume from their checkpoints, and every episode has exactly one point.

The resumed curves are compared with a direct, uninterrupted run of learners.running.training.execute: a resumed
run must not only be complete, it must be the same run.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable

import numpy as np
import pytest
from databases import KINDS
from gates import Gate
from server_harness import LiveServer, experiment_body, pid_alive, wait_until

from learners.analysis.experiment import run_seed
from learners.running.events import CurvePoints, TrainingEvent
from learners.running.training import RunSpec, execute
from sim.scenario import Scenario

# Neuro-evolution on the dense world: a learner with real state to checkpoint (population, fitnesses, generator).
# A run is kept in flight by the test's gate (tests/gates.py), held before episode HOLD: past its checkpoint at 40
# (the harness checkpoints every 20), so a resumed run trains episodes 40-54 again.
EPISODES = 200
HOLD = 55


# Each test runs on SQLite and on PostgreSQL (tests/server/databases.py).
pytestmark = pytest.mark.parametrize("server_database", KINDS, indirect=True)


def direct_objectives(config: dict, label: str, index: int) -> list[float]:
    learner = next(le for le in config["learners"] if le["label"] == label)
    spec = RunSpec(learner=learner["kind"], learner_params=learner["params"],
                   scenario=Scenario.model_validate(config["scenario"]), episodes=config["episodes"],
                   seed=run_seed(config["seed"], index), eval_every=config["eval_every"],
                   eval_starts=config["eval_starts"])  # fmt: skip
    events: list[TrainingEvent] = []
    execute(spec, events.append)
    return [p.objective for e in events if isinstance(e, CurvePoints) for p in e.points]


def per_run_curves(server: LiveServer, experiment_id: int) -> dict[tuple[str, int], list]:
    body = server.get(f"/api/experiments/{experiment_id}/curves", params={"runs": "true"}).json()
    return {(c["learner"], rv["index"]): rv["values"] for c in body["learners"] for rv in c["run_values"]}


def assert_complete(server: LiveServer, experiment_id: int, runs: int) -> None:
    body = server.get(f"/api/experiments/{experiment_id}/curves").json()
    for curve in body["learners"]:
        assert curve["episode"] == list(range(EPISODES)), curve["learner"]
        assert curve["n"] == [runs] * EPISODES, curve["learner"]
    for key, values in per_run_curves(server, experiment_id).items():
        assert len(values) == EPISODES and None not in values, key
    evaluations = server.get(f"/api/experiments/{experiment_id}/evaluations").json()
    for curve in evaluations["learners"]:
        assert curve["episode"] == list(range(50, EPISODES + 1, 50)) and set(curve["n"]) == {runs}


# Both ways a worker starts (EVONAV_WORKER_START): forked from the forkserver (the default on Linux), or spawned.
@pytest.mark.parametrize("start", ["forkserver", "spawn"])
def test_a_worker_killed_mid_run_resumes_from_its_checkpoint(
    live_server: Callable[..., LiveServer], gate: Gate, start: str
) -> None:
    server = live_server(workers=1, worker_start=start, test_gate_dir=gate.hold(HOLD).directory)
    exp = server.create(experiment_body(scenario={"preset": "dense"}, learners=[{"kind": "neuroevolution"}],
                                        runs=1, episodes=EPISODES, eval_every=50))  # fmt: skip
    (victim,) = gate.wait_held(HOLD)
    (run,) = wait_until(lambda: [r for r in server.runs(exp["id"]) if r["episodes_done"] == HOLD], 30, "the points")
    assert (run["status"], run["worker_pid"], run["checkpoint_episode"]) == ("running", victim, 40)
    os.kill(victim, signal.SIGKILL)
    gate.release(HOLD)

    done = server.wait_status(exp["id"], {"done", "failed"}, timeout=90)
    (run,) = server.runs(exp["id"])
    assert done["status"] == "done", run
    assert (run["attempts"], run["deaths"], run["episodes_done"]) == (2, 1, EPISODES)
    assert run["error"] is None  # cleared when it finished; `deaths` keeps the story
    assert_complete(server, exp["id"], runs=1)
    resumed = per_run_curves(server, exp["id"])[("neuroevolution", 0)]
    assert resumed == direct_objectives(done["config"], "neuroevolution", 0)


def test_a_run_whose_worker_keeps_dying_fails_with_the_reason(
    live_server: Callable[..., LiveServer], gate: Gate
) -> None:
    server = live_server(workers=1, retry_limit=1, test_gate_dir=gate.hold(10).directory)
    exp = server.create(experiment_body(learners=[{"kind": "policy-gradient"}], runs=1, episodes=100))
    killed: list[int] = []
    for _attempt in (1, 2):
        (worker,) = gate.wait_held(10, besides=killed)  # each attempt is held there in turn
        os.kill(worker, signal.SIGKILL)
        killed.append(worker)
    failed = server.wait_status(exp["id"], {"failed"}, timeout=30)
    (run,) = server.runs(exp["id"])
    assert failed["progress"]["runs_failed"] == 1
    assert run["status"] == "failed" and run["deaths"] == 2
    assert "SIGKILL" in run["error"] and "retry limit 1" in run["error"]


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM], ids=["killed", "stopped"])
def test_a_server_stopped_mid_experiment_finishes_it_after_a_restart(
    live_server: Callable[..., LiveServer], gate: Gate, sig: signal.Signals
) -> None:
    server = live_server(workers=2, test_gate_dir=gate.hold(HOLD).directory)
    exp = server.create(experiment_body(scenario={"preset": "dense"}, runs=2, episodes=EPISODES, eval_every=50))
    workers = gate.wait_held(HOLD, count=2)  # two of the four runs, each held mid-run; the other two queued

    def held_runs() -> list[dict] | None:
        rs = [r for r in server.runs(exp["id"]) if r["status"] == "running"]
        return rs if sorted(r["worker_pid"] or 0 for r in rs) == workers else None

    running = wait_until(held_runs, 30, f"the runs of workers {workers} to be seen running")

    server.stop(sig)
    # Orphaned workers notice their server is gone and stop by themselves (a stopped server stops them), held or not.
    wait_until(lambda: not any(pid_alive(p) for p in workers), 20, f"workers {workers} to exit")

    gate.release(HOLD)
    server.start()
    done = server.wait_status(exp["id"], {"done", "failed"}, timeout=120)
    assert done["status"] == "done", server.runs(exp["id"])
    runs = server.runs(exp["id"])
    assert all(r["episodes_done"] == EPISODES and r["deaths"] == 0 for r in runs), runs
    # The runs held when the server stopped are the ones resumed; the queued ones started once, after the restart.
    resumed = {(r["learner"], r["index"]) for r in runs if r["attempts"] == 2}
    assert resumed == {(r["learner"], r["index"]) for r in running}, runs
    assert all(r["attempts"] == 1 for r in runs if (r["learner"], r["index"]) not in resumed), runs
    assert_complete(server, exp["id"], runs=2)
    label, index = sorted(resumed)[0]
    assert per_run_curves(server, exp["id"])[(label, index)] == direct_objectives(done["config"], label, index)
    nets = server.get("/api/networks", params={"experiment": exp["id"]}).json()
    assert nets["total"] == 2 and np.all([n["kind"] == "neuroevolution" for n in nets["items"]])
