"""Cancel stops running runs within seconds and keeps what they produced; delete removes everything."""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import pytest
from databases import KINDS
from server_harness import LiveServer, experiment_body, pid_alive, wait_until

# Each test runs on SQLite and on PostgreSQL (tests/server/databases.py).
pytestmark = pytest.mark.parametrize("server_database", KINDS, indirect=True)


def busy_experiment(server: LiveServer, runs: int = 3) -> dict:
    """Policy gradient runs long enough to be interrupted; with 2 workers, the third run waits."""
    exp = server.create(experiment_body(learners=[{"kind": "policy-gradient"}], runs=runs, episodes=5000))

    def started() -> bool:
        rs = server.runs(exp["id"])
        return sum(r["status"] == "running" and r["episodes_done"] >= 10 for r in rs) == 2

    wait_until(started, 60, "two runs to be training")
    return exp


def test_cancel_stops_running_runs_within_seconds_and_keeps_their_points(
    live_server: Callable[..., LiveServer],
) -> None:
    server = live_server(workers=2, worker_nice=7)
    exp = busy_experiment(server)
    workers = [r["worker_pid"] for r in server.runs(exp["id"]) if r["worker_pid"]]
    assert all(os.getpriority(os.PRIO_PROCESS, p) == 7 for p in workers)  # training yields to the API
    # While it trains: progress with a rate and an ETA, and curves of what is there so far.
    progress = server.experiment(exp["id"])["progress"]
    assert progress["runs_running"] == 2 and progress["runs_queued"] == 1
    assert progress["rate_episodes_per_s"] > 0 and progress["eta_s"] > 0 and 0 < progress["fraction"] < 1
    live = server.get(f"/api/experiments/{exp['id']}/curves").json()["learners"][0]
    assert live["n"][:10] == [2] * 10 and len(live["episode"]) < 5000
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
    assert len(trained) == 2 and all(x["episodes_done"] >= 10 for x in trained)
    assert [x["episodes_done"] for x in runs if x["attempts"] == 0] == [0]  # the queued one never started

    curve = server.get(f"/api/experiments/{exp['id']}/curves").json()["learners"][0]
    done = min(x["episodes_done"] for x in trained)
    assert curve["n"][:done] == [2] * done  # what was produced is kept, one point per episode and run
    assert len(curve["episode"]) == max(x["episodes_done"] for x in trained)

    detail = server.experiment(exp["id"])
    assert detail["status"] == "cancelled" and detail["finished_at"] is not None
    assert detail["progress"]["runs_cancelled"] == 3
    again = server.post(f"/api/experiments/{exp['id']}/cancel")
    assert again.status_code == 200 and again.json()["status"] == "cancelled"  # harmless

    # The freed workers take the next experiment.
    nxt = server.create(experiment_body(learners=[{"kind": "rule-based"}], runs=1, episodes=10))
    assert server.wait_status(nxt["id"], {"done"}, timeout=60)["status"] == "done"


def test_delete_kills_the_workers_and_removes_everything(live_server: Callable[..., LiveServer]) -> None:
    server = live_server(workers=2)
    exp = busy_experiment(server)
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
