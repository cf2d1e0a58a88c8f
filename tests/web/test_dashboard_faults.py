"""A stalled experiment says why on its page and in the list, and a run's incidents show in its runs table.

The fault is real, as in tests/server/test_faults.py: the database on a tmpfs the test mounts (root only; CI
runs as root) and fills while the experiment trains, then grows.
"""

from __future__ import annotations

import os
import signal
from pathlib import Path

from gates import Gate
from playwright.sync_api import expect
from server_harness import LiveServer, experiment_body, wait_until
from test_faults import fill, grow, tmpfs

# The run is held in flight by the test's gate (tests/gates.py) before episode HOLD, past its checkpoint at 40 (the
# harness checkpoints every 20): its worker is killed there, and the resumed run, which trains 40-49 again, is held
# there again until the disk is full. Released, its next write finds no room.
EPISODES = 200
HOLD = 50


def test_a_stalled_experiment_says_why_and_its_runs_show_their_incidents(page, gate: Gate, tmp_path: Path) -> None:  # noqa: ANN001
    with tmpfs(tmp_path / "disk", "8m") as disk:
        server = LiveServer(tmp_path / "data", database_url=f"sqlite:///{disk / 'evonav.db'}", workers=1,
                            test_gate_dir=gate.hold(HOLD).directory)  # fmt: skip
        server.start()
        try:
            exp = server.create(experiment_body(learners=[{"kind": "neuroevolution"}], runs=1, episodes=EPISODES))
            (victim,) = gate.wait_held(HOLD)
            (run,) = wait_until(lambda: [r for r in server.runs(exp["id"]) if r["episodes_done"] == HOLD], 30, "points")
            assert (run["status"], run["worker_pid"], run["checkpoint_episode"]) == ("running", victim, 40)
            os.kill(victim, signal.SIGKILL)
            wait_until(lambda: server.runs(exp["id"])[0]["deaths"] == 1, 30, "the death to be noticed")
            gate.wait_held(HOLD, besides=[victim])  # resumed from episode 40, and held again

            def resumed() -> dict | None:
                (r,) = server.runs(exp["id"])
                return r if r["episodes_done"] == HOLD and r["attempts"] == 2 else None

            run = wait_until(resumed, 30, "the resumed run's points")
            assert (run["status"], run["deaths"], run["checkpoint_episode"]) == ("running", 1, 40)
            # The disk fills while the run is held, every episode it trained written; released, it writes again.
            filler = fill(disk)
            gate.release(HOLD)

            page.goto(f"{server.url}/experiments/{exp['id']}")
            incidents = page.locator(f"tr[data-run='{run['id']}'] .incidents")
            expect(incidents.locator("summary")).to_have_text("1 incident")
            incidents.locator("summary").click()
            expect(incidents).to_contain_text("the worker died (killed by signal SIGKILL)")

            stalled = page.locator("#progress-h + .progress .stalled")
            expect(stalled).to_contain_text("Stalled: the database cannot write (disk full", timeout=30_000)
            expect(stalled).to_contain_text("carries on by itself")
            page.goto(f"{server.url}/")
            expect(page.locator(f"tr[data-id='{exp['id']}'] .stalled")).to_contain_text("disk full")

            grow(disk, "64m")
            filler.unlink()
            expect(page.locator(f"tr[data-id='{exp['id']}'] .stalled")).to_be_hidden(timeout=30_000)
            server.wait_status(exp["id"], {"done"}, timeout=120)
            (run,) = server.runs(exp["id"])
            assert (run["status"], run["episodes_done"], run["attempts"], run["deaths"]) == ("done", EPISODES, 2, 1)
        finally:
            server.kill_group()
