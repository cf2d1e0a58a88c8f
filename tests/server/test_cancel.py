"""Cancel stops running runs within seconds and keeps what they produced; delete removes everything."""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import pytest
from databases import KINDS
from gates import Gate
from server_harness import LiveServer, experiment_body, pid_alive, wait_until

# Each test runs on SQLite and on PostgreSQL (tests/server/databases.py).
pytestmark = pytest.mark.parametrize("server_database", KINDS, indirect=True)


HOLD = 30  # the gate (tests/gates.py) holds every run before this episode: in flight until the test acts


def busy_experiment(server: LiveServer, gate: Gate, runs: int = 3) -> dict:
    """Policy gradient runs held in flight at episode HOLD; with 2 workers, the third run waits."""
    exp = server.create(experiment_body(learners=[{"kind": "policy-gradient"}], runs=runs, episodes=200))
    gate.wait_held(HOLD, count=2)

    def seen() -> bool:
        return sum(r["status"] == "running" and r["episodes_done"] == HOLD for r in server.runs(exp["id"])) == 2

    wait_until(seen, 30, f"two runs to be seen held at episode {HOLD}")
    return exp


def test_cancel_stops_running_runs_within_seconds_and_keeps_their_points(
    live_server: Callable[..., LiveServer], gate: Gate
) -> None:
    server = live_server(workers=2, worker_nice=7, test_gate_dir=gate.hold(HOLD).directory)
    exp = busy_experiment(server, gate)
    workers = [r["worker_pid"] for r in server.runs(exp["id"]) if r["worker_pid"]]
    assert all(os.getpriority(os.PRIO_PROCESS, p) == 7 for p in workers)  # training yields to the API
    # While it trains: progress with a rate and an ETA, and curves of what is there so far.
    progress = server.experiment(exp["id"])["progress"]
    assert progress["runs_running"] == 2 and progress["runs_queued"] == 1
    assert progress["rate_episodes_per_s"] > 0 and progress["eta_s"] > 0 and 0 < progress["fraction"] < 1
    live = server.get(f"/api/experiments/{exp['id']}/curves").json()["learners"][0]
    assert live["n"] == [2] * HOLD and live["episode"] == list(range(HOLD))
    t0 = time.monotonic()
    r = server.post(f"/api/experiments/{exp['id']}/cancel")
    assert r.status_code == 200 and r.json()["status"] == "cancelled"

    def all_cancelled() -> list[dict] | None:
        rs = server.runs(exp["id"])
        return rs if all(x["status"] == "cancelled" for x in rs) else None

    runs = wait_until(all_cancelled, 10, "every run to be cancelled")
    assert time.monotonic() - t0 < 10
    wait_until(lambda: not any(pid_alive(p) for p in workers), 10, "the workers to exit")
    trained = [x for x in runs if x["attempts"] == 1]
    assert len(trained) == 2 and all(x["episodes_done"] == HOLD for x in trained)
    assert [x["episodes_done"] for x in runs if x["attempts"] == 0] == [0]  # the queued one never started

    curve = server.get(f"/api/experiments/{exp['id']}/curves").json()["learners"][0]
    assert curve["n"] == [2] * HOLD  # what was produced is kept, one point per episode and run

    detail = server.experiment(exp["id"])
    assert detail["status"] == "cancelled" and detail["finished_at"] is not None
    assert detail["progress"]["runs_cancelled"] == 3
    again = server.post(f"/api/experiments/{exp['id']}/cancel")
    assert again.status_code == 200 and again.json()["status"] == "cancelled"  # harmless

    # The freed workers take the next experiment.
    nxt = server.create(experiment_body(learners=[{"kind": "rule-based"}], runs=1, episodes=10))
    assert server.wait_status(nxt["id"], {"done"}, timeout=60)["status"] == "done"


def test_delete_kills_the_workers_and_removes_everything(live_server: Callable[..., LiveServer], gate: Gate) -> None:
    server = live_server(workers=2, test_gate_dir=gate.hold(HOLD).directory)
    exp = busy_experiment(server, gate)
    workers = [r["worker_pid"] for r in server.runs(exp["id"]) if r["worker_pid"]]
    assert server.delete(f"/api/experiments/{exp['id']}").status_code == 204
    wait_until(lambda: not any(pid_alive(p) for p in workers), 10, "the workers to be killed")
    assert server.get(f"/api/experiments/{exp['id']}").status_code == 404
    assert server.get(f"/api/experiments/{exp['id']}/curves").status_code == 404
    assert server.get("/api/experiments").json()["total"] == 0
    assert server.get("/api/health").json()["runs_running"] == 0

    # Nothing of it leaks into what comes next: a new experiment runs and gets a new id.
    nxt = server.create(experiment_body(learners=[{"kind": "rule-based"}], runs=2, episodes=10))
    assert nxt["id"] > exp["id"]
    assert server.wait_status(nxt["id"], {"done"}, timeout=60)["status"] == "done"
    assert server.get(f"/api/experiments/{nxt['id']}/curves").json()["learners"][0]["n"] == [2] * 10
