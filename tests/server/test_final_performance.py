"""One rule for a run's final performance (learners.analysis.finals), and `evonav train` and the service agree on it.

The same experiment (scenario, learners, episodes, runs, seed) trained by the command line and by the service
gives the same runs, episode for episode (run seeds and episode generators are the same), so each run's final
performance must come out the same number: the CLI computes it from the points its workers sent, the service
from the points it stored.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from server_harness import LiveServer

from learners.analysis.finals import FINAL_PERFORMANCE, final_performance
from learners.analysis.statistics import final_mean, final_window


@pytest.mark.parametrize(("episodes", "window"), [(0, 1), (1, 1), (9, 1), (10, 1), (11, 2), (15, 2), (25, 3),
                                                  (30, 3), (2000, 200), (2001, 201)])  # fmt: skip
def test_the_window_is_the_last_tenth_rounded_up_and_at_least_one(episodes: int, window: int) -> None:
    assert final_window(episodes) == window


def test_final_performance_is_the_mean_of_the_window_without_missing_points() -> None:
    values = np.arange(25, dtype=float)  # the window: the last 3 (22, 23, 24)
    assert final_performance(values) == pytest.approx(23.0)
    values[23] = math.nan  # a point not stored is left out; the window does not grow to make up for it
    assert final_performance(values) == pytest.approx(23.0)
    values[22:] = math.nan
    assert final_performance(values) is None
    assert final_performance([]) is None
    assert final_mean([True, False, True, True]) == 1.0  # the reached fraction over the same window
    assert "last 10%" in FINAL_PERFORMANCE and "ceil(n / 10)" in FINAL_PERFORMANCE


def test_the_command_line_and_the_service_give_each_run_the_same_final_performance(
    live_server: Callable[..., LiveServer], tmp_path: Path
) -> None:
    # 25 episodes: the window is 3 (rounded up), where rounding to the nearest would have given 2.
    setup = {"preset": "no-obstacles", "learners": ["neuroevolution", "random"], "episodes": 25, "runs": 2, "seed": 3}
    out = tmp_path / "cli"
    cli = subprocess.run(
        [sys.executable, "-m", "server.cli", "train", "--scenario", setup["preset"], "--learners",
         ",".join(setup["learners"]), "--episodes", str(setup["episodes"]), "--runs", str(setup["runs"]),
         "--workers", "2", "--seed", str(setup["seed"]), "--out", str(out), "--quiet"],
        capture_output=True, text=True, timeout=240,
    )  # fmt: skip
    assert cli.returncode == 0, cli.stderr
    summary = json.loads((out / "summary.json").read_text())

    server = live_server()
    exp = server.create(
        {
            "name": "the CLI's experiment",
            "scenario": {"preset": setup["preset"]},
            "learners": [{"kind": k} for k in setup["learners"]],
            "episodes": setup["episodes"],
            "runs": setup["runs"],
            "seed": setup["seed"],
        }
    )
    assert server.wait_status(exp["id"], {"done", "failed"}, timeout=180)["status"] == "done"
    runs = server.runs(exp["id"])
    assert len(runs) == 4
    for r in runs:
        from_cli = summary["learners"][r["learner"]]["final_performance_runs"][r["index"]]
        assert r["final_performance"] is not None and r["final_performance"] == from_cli, (r, from_cli)
    for learner in setup["learners"]:
        mine = [r["final_performance"] for r in runs if r["learner"] == learner]
        assert summary["learners"][learner]["final_performance_mean"] == pytest.approx(np.mean(mine), rel=1e-12)
