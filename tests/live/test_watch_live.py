"""Watching a run while it trains: scene updates through the dashboard's port, and training undisturbed.

A real server and real workers: the viewer connects through the relay while an experiment trains, receives
the robot's poses and the ring of qualities of an episode the worker recorded for it, and that episode is
exactly the one stored for its curve point. Watching changes nothing about the run: the same experiment
unwatched gives the same curve. When the viewer leaves, the run is no longer watched and frames stop.
"""

from __future__ import annotations

import re

import numpy as np
from gates import Gate
from server_harness import LiveServer, wait_until
from viser_client import run as arun
from viser_client import watch

# The runs are paced by the test's gate (tests/gates.py), PACE s before each episode: a run trains for at least
# EPISODES x PACE s, longer than the viewer is given to see 20 frames (WATCH_S), slowly enough that its worker
# records episodes for the viewer all along; and they are held before their last episode, so that they are still
# training whatever the viewer took, until the test releases them to finish.
PACE = 0.1
EPISODES = 1200
WATCH_S = 90


def body(name: str) -> dict:
    return {
        "name": name,
        "scenario": {"preset": "dense"},
        "learners": [{"kind": "neuroevolution"}],
        "episodes": EPISODES,
        "runs": 1,
        "seed": 3,
        "eval_every": 0,
    }


def test_a_viewer_watches_a_training_run_and_the_run_is_undisturbed(live_server, gate: Gate) -> None:
    server: LiveServer = live_server(workers=2, test_gate_dir=gate.pace(PACE).hold(EPISODES - 1).directory)
    watched = server.create(body("watched"))
    quiet = server.create(body("unwatched"))
    run = wait_until(
        lambda: next((r for r in server.runs(watched["id"]) if r["status"] == "running"), None), 60, "the run to start"
    )
    ws = server.url.replace("http://", "ws://")

    def enough(r) -> bool:
        return len(r.updates("/robot", "position")) > 20 and len(r.updates("/robot/ring", "points")) > 20

    rec = arun(watch(f"{ws}/viser/run/{run['id']}", until=enough, timeout=WATCH_S))
    assert enough(rec), [m["type"] for m in rec.messages][:40]
    panel = rec.panel_text()
    assert "live: the run is training" in panel
    shown = int(re.findall(r"\*\*Episode\*\* (\d+)", panel)[-1])
    assert server.experiment(watched["id"])["status"] == "running"  # held before its last episode

    # The robot moves and the ring changes: a real episode, step by step.
    xy = np.array([p[:2] for p in rec.updates("/robot", "position")])
    assert np.ptp(xy[:, 0]) + np.ptp(xy[:, 1]) > 0.1
    rings = {np.asarray(r).tobytes() for r in rec.updates("/robot/ring", "points")}
    assert len(rings) > 10
    # ... and it is exactly the stored episode of that number (the worker recorded it as it trained; its point is
    # written with the next batch).
    path = f"/api/runs/{run['id']}/episodes/{shown}/trajectory.json"
    stored = wait_until(lambda: (r := server.get(path)).status_code == 200 and r, 30, f"episode {shown} stored")
    true_xy = np.array(stored.json()["trajectory"]["true_pose"])[:, :2]
    index = [int(np.argmin(np.hypot(*(true_xy - p).T))) for p in xy]
    assert np.allclose(xy, true_xy[index], atol=1e-9) and index == sorted(index)

    # The viewer has gone: the run is no longer watched, and its worker stops recording.
    wait_until(lambda: server.get("/api/live").json()["watched_runs"] == [], 15, "the watch to end")
    offered = server.get("/api/live").json()["frames"]
    assert offered >= 1
    gate.release()  # both runs finish
    server.wait_status(watched["id"], {"done"}, timeout=300)
    server.wait_status(quiet["id"], {"done"}, timeout=300)
    assert server.get("/api/live").json()["frames"] <= offered + 1  # at most one was on its way

    # Watching changed nothing: the watched run's curve is the unwatched twin's, point for point.
    def curve(exp: dict) -> list[float]:
        return server.get(f"/api/experiments/{exp['id']}/curves", params={"runs": "true"}).json()["learners"][0][
            "run_values"
        ][0]["values"]

    assert len(curve(watched)) == EPISODES and curve(watched) == curve(quiet)
