"""How local workers start (forkserver or spawn), with real processes: a worker follows its server, not its parent.

A worker forked by the forkserver has the forkserver as its parent process, so "my parent has changed" says
nothing about the server. These tests kill a real server process (a Python process that drives a
LocalExecutor) and check that its workers, training or waiting for a run, exit by themselves; and that a
forkserver killed under a training run costs that run an unfinished exit, never a second process training it.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import textwrap
from collections.abc import Iterator

import pytest
from gates import Gate
from server_harness import pid_alive, wait_until

from learners.running.training import RunSpec
from server.executor.events import Done, Exited, Started
from server.executor.local import LocalExecutor
from server.settings import Settings
from sim.presets import load_preset

METHODS = ["forkserver", "spawn"]


def run_spec(episodes: int) -> RunSpec:
    return RunSpec(learner="rule-based", scenario=load_preset("no-obstacles"), episodes=episodes, seed=1, eval_every=0)


def parent_of(pid: int) -> int:
    with open(f"/proc/{pid}/stat") as f:
        return int(f.read().rsplit(")", 1)[1].split()[1])


# The server: a LocalExecutor training one run held in flight by the test's gate (a worker busy) and a short one (a
# worker then kept warm, waiting for its next run), printing both workers' pids once they have started, then
# serving until killed.
SERVER = textwrap.dedent(
    """
    import json, sys, time
    from server.executor.events import Done, Started
    from learners.running.training import RunSpec
    from server.executor.local import LocalExecutor
    method, long_spec, short_spec = (sys.argv[1], *map(RunSpec.model_validate_json, sys.argv[2:]))
    executor = LocalExecutor(batch=5, start=method, reuse_runs=5, idle_s=3600)
    executor.submit(1, long_spec, None)
    executor.submit(2, short_spec, None)
    pids, done = {}, False
    while len(pids) < 2 or not done:
        for run_id, event in executor.poll(0.2):
            if isinstance(event, Started):
                pids[run_id] = event.pid
            done = done or (run_id == 2 and isinstance(event, Done))
    print(json.dumps({"training": pids[1], "warm": pids[2]}), flush=True)
    while True:
        executor.poll(0.2)
    """
)


@pytest.fixture
def server() -> Iterator[list[subprocess.Popen[str]]]:
    started: list[subprocess.Popen[str]] = []
    yield started
    for p in started:  # the server, its forkserver and its workers share the server's session
        if p.poll() is None:
            p.kill()
        p.wait(10)
        with contextlib.suppress(ProcessLookupError):
            os.killpg(p.pid, signal.SIGKILL)


@pytest.mark.parametrize("method", METHODS)
def test_the_workers_of_a_killed_server_exit_by_themselves(
    server: list[subprocess.Popen[str]], gate: Gate, method: str
) -> None:
    p = subprocess.Popen(
        [sys.executable, "-c", SERVER, method, run_spec(20).model_dump_json(), run_spec(2).model_dump_json()],
        stdout=subprocess.PIPE,
        text=True,
        start_new_session=True,
        env={**os.environ, **gate.hold(10).env},  # the 20-episode run waits before its episode 10
    )
    server.append(p)
    assert p.stdout is not None
    workers = json.loads(p.stdout.readline())
    assert gate.wait_held(10) == [workers["training"]]
    (parent,) = {parent_of(pid) for pid in workers.values()}
    # The case a parent pid could not tell: a forked worker's parent is the forkserver, not the server.
    assert (parent != p.pid) == (method == "forkserver")

    p.kill()  # kill -9: the server says nothing to anyone
    p.wait(10)
    for role, pid in workers.items():
        wait_until(lambda pid=pid: not pid_alive(pid), 20, f"the {role} worker {pid} to exit")
    # And the forkserver goes with its last worker: nothing of the server is left behind.
    wait_until(lambda: not pid_alive(parent), 20, f"the forkserver {parent} to exit")


class Events:
    """An executor's events, polled on demand and kept by run and kind."""

    def __init__(self, executor: LocalExecutor) -> None:
        self.executor = executor
        self.seen: dict[tuple[int, type], object] = {}

    def first(self, run_id: int, kind: type):
        for rid, event in self.executor.poll(0.2):
            self.seen.setdefault((rid, type(event)), event)
        return self.seen.get((run_id, kind))


def test_a_killed_forkserver_costs_its_run_an_unfinished_exit_and_the_next_run_starts(process_gate: Gate) -> None:
    executor = LocalExecutor(batch=5, grace_s=2.0, start="forkserver")
    events = Events(executor)
    try:
        process_gate.hold(10)  # run 1 is held mid-run (tests/conftest.py: the gate of this process's workers)
        executor.submit(1, run_spec(20), None)
        pid = wait_until(lambda: events.first(1, Started), 60, "run 1 to start").pid
        assert process_gate.wait_held(10) == [pid]
        os.kill(parent_of(pid), signal.SIGKILL)  # the forkserver
        exited = wait_until(lambda: events.first(1, Exited), 30, "run 1 to be reported ended")
        assert exited.finished is False
        # Its worker lost the pipe to the executor, so it stops rather than train a run that is given to another.
        wait_until(lambda: not pid_alive(pid), 20, f"worker {pid} to exit")

        executor.submit(2, run_spec(3), None)  # a new forkserver starts for it
        wait_until(lambda: events.first(2, Done), 60, "run 2 to finish")
    finally:
        executor.shutdown(2.0)


def test_the_worker_start_method_is_a_setting(monkeypatch: pytest.MonkeyPatch) -> None:
    assert Settings().worker_start == ("forkserver" if sys.platform.startswith("linux") else "spawn")
    monkeypatch.setenv("EVONAV_WORKER_START", "spawn")
    assert Settings().worker_start == "spawn"
    monkeypatch.setenv("EVONAV_WORKER_START", "fork")  # a plain fork of the threaded server: never
    with pytest.raises(ValueError, match="worker_start"):
        Settings()
