"""A worker whose run ends is given its next run before that end is written, through the real service.

Writing a run's end (its last points, its final metrics, the network) took 15-30 ms of the supervisor's thread,
and a worker waited all of it before its next run: at a paper-scale experiment's 240 runs on two workers, about
1% of the wall time. So the next run is claimed first: with one worker, each run starts before the one before
it is marked finished, and every run still ends done, with all of its episodes.
"""

from __future__ import annotations

from collections.abc import Callable
from datetime import datetime

from server_harness import LiveServer, experiment_body


def test_the_next_run_starts_before_the_end_of_the_last_one_is_written(live_server: Callable[..., LiveServer]):
    server = live_server(workers=1)
    body = experiment_body(learners=[{"kind": "rule-based"}], runs=4, episodes=10)
    done = server.wait_status(server.create(body)["id"], {"done", "failed"}, timeout=90)
    assert done["status"] == "done"
    runs = sorted(server.runs(done["id"]), key=lambda r: datetime.fromisoformat(r["started_at"]))
    assert [(r["status"], r["episodes_done"], r["attempts"]) for r in runs] == [("done", 10, 1)] * 4
    for before, after in zip(runs, runs[1:], strict=False):
        assert datetime.fromisoformat(after["started_at"]) < datetime.fromisoformat(before["finished_at"])
