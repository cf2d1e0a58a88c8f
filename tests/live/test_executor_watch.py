"""The executor's watch/frame contract with real worker processes (server/executor/local.py's docstring).

`watch(run_id, True)` makes the run's worker record episodes and send them as `Frame` events (at most one a
second, latest wins); `watch(run_id, False)` stops them; a frame never replaces or delays a curve point, and a
worker reused for the next run does not carry the watch over.
"""

from __future__ import annotations

import time

from gates import Gate

from learners.running.training import RunSpec
from server.executor.events import CurveArrays, Done, ExecutorEvent, Frame, RunEvent, Started
from server.executor.local import LocalExecutor
from sim.presets import load_preset

# Every run is paced by the test process's gate (tests/conftest.py's process_gate), PACE s before each episode:
# a run of EPISODES trains for at least EPISODES x PACE s, longer than the test's timed phases with it (13 s
# together), and fast enough that its worker has an episode to record for every frame (about one a second) while
# it is watched.
PACE = 0.02
EPISODES = 2000


def run_spec(episodes: int, seed: int = 1) -> RunSpec:
    return RunSpec(learner="neuroevolution", scenario=load_preset("dense"), episodes=episodes, seed=seed,
                   eval_every=0)  # fmt: skip


def collect(
    executor: LocalExecutor, seconds: float, until: tuple[int, type[RunEvent]] | None = None
) -> list[ExecutorEvent]:
    """Events for `seconds` (or, with `until`, until that run sends that event, within 60 s)."""
    events: list[ExecutorEvent] = []
    deadline = time.monotonic() + (60.0 if until else seconds)
    while time.monotonic() < deadline:
        events.extend(executor.poll(0.1))
        if until and any(r == until[0] and isinstance(e, until[1]) for r, e in events):
            break
    return events


def frames(events: list[ExecutorEvent], run_id: int) -> list[Frame]:
    return [e for r, e in events if r == run_id and isinstance(e, Frame)]


def test_frames_flow_only_while_a_run_is_watched_and_never_carry_over(process_gate: Gate) -> None:
    process_gate.pace(PACE)
    executor = LocalExecutor(batch=5, grace_s=2.0, reuse_runs=5)
    try:
        t0 = time.monotonic()
        executor.submit(1, run_spec(EPISODES), None)
        quiet = collect(executor, 0, until=(1, CurveArrays))  # training (a worker starts slower on a loaded machine)
        quiet += collect(executor, 3.0)  # unwatched
        assert any(isinstance(e, CurveArrays) for _, e in quiet) and not frames(quiet, 1)

        executor.watch(1, True)
        watched = collect(executor, 4.5)
        got = frames(watched, 1)
        assert 2 <= len(got) <= 6, len(got)  # about one a second
        for frame in got:
            tr = frame.trajectory
            assert tr.true_pose.shape == (frame.summary["steps"] + 1, 3) and tr.quality.shape[1] == 360
            assert frame.point.episode == frame.episode and frame.run_id == 1
        episodes = [f.episode for f in got]
        assert episodes == sorted(episodes) and len(set(episodes)) == len(episodes)
        # Curve points kept flowing, one per episode, none skipped.
        points = [p.episode for _, e in quiet + watched if isinstance(e, CurveArrays) for p in e.points]
        assert points == list(range(len(points)))
        assert len(points) <= (time.monotonic() - t0) / PACE + 1  # paced: the gate reached the worker

        executor.watch(1, False)
        collect(executor, 1.5)  # a frame may have been on its way
        assert not frames(collect(executor, 3.0), 1)

        executor.cancel(1)
        deadline = time.monotonic() + 20
        while 1 in executor.running and time.monotonic() < deadline:
            executor.poll(0.1)

        # A watched run that ends with done leaves its worker warm; the next run there is not watched.
        executor.submit(3, run_spec(40, seed=3), None)
        executor.watch(3, True)
        third = collect(executor, 0, until=(3, Done))
        assert any(isinstance(e, Done) for r, e in third if r == 3) and frames(third, 3)
        pid = next(e.pid for r, e in third if r == 3 and isinstance(e, Started))
        executor.submit(4, run_spec(EPISODES, seed=4), None)
        fourth = collect(executor, 3.0)
        assert next(e.pid for r, e in fourth if r == 4 and isinstance(e, Started)) == pid
        assert any(isinstance(e, CurveArrays) for r, e in fourth if r == 4) and not frames(fourth, 4)
        executor.watch(99, True)  # a run this executor does not have: nothing happens
    finally:
        executor.shutdown(2.0)
