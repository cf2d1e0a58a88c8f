"""A stalled experiment says why on its page and in the list, and a run's incidents show in its runs table.

The fault is real, as in tests/server/test_faults.py: the database on a tmpfs the test mounts (root only; CI
runs as root) and fills while the experiment trains, then grows.
"""

from __future__ import annotations

import os
import signal
from pathlib import Path

from playwright.sync_api import expect
from server_harness import LiveServer, experiment_body, wait_until
from test_faults import fill, grow, tmpfs


def test_a_stalled_experiment_says_why_and_its_runs_show_their_incidents(page, tmp_path: Path) -> None:  # noqa: ANN001
    with tmpfs(tmp_path / "disk", "8m") as disk:
        server = LiveServer(tmp_path / "data", database_url=f"sqlite:///{disk / 'evonav.db'}", workers=1)
        server.start()
        try:
            # Long enough to be still training when the disk fills (3000 episodes were sometimes over first).
            exp = server.create(experiment_body(learners=[{"kind": "neuroevolution"}], runs=1, episodes=12000))

            def worker() -> int | None:
                (run,) = server.runs(exp["id"])
                early = (run["checkpoint_episode"] or 0) >= 20 and run["episodes_done"] < 1500
                return run["worker_pid"] if early and run["status"] == "running" else None

            os.kill(wait_until(worker, 60, "a checkpoint early in the run"), signal.SIGKILL)
            wait_until(lambda: server.runs(exp["id"])[0]["deaths"] == 1, 30, "the death to be noticed")
            wait_until(lambda: server.runs(exp["id"])[0]["status"] == "running", 30, "the run to resume")
            # The disk fills as soon as the run resumes, early in it: filled after the page's first checks, on a
            # loaded machine the run was sometimes over first.
            run_id = server.runs(exp["id"])[0]["id"]
            filler = fill(disk)

            page.goto(f"{server.url}/experiments/{exp['id']}")
            incidents = page.locator(f"tr[data-run='{run_id}'] .incidents")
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
        finally:
            server.kill_group()
