"""The local executor with real worker processes: warm reuse across runs, and what ends a worker's process."""

from __future__ import annotations

import os
import signal
import time

import pytest
from gates import Gate
from server_harness import pid_alive

from learners.running.training import RunSpec
from server.executor.events import Done, ExecutorEvent, Exited, RunEvent, Started, Stopped
from server.executor.local import LocalExecutor
from sim.presets import load_preset


def run_spec(episodes: int = 3, seed: int = 1) -> RunSpec:
    return RunSpec(learner="rule-based", scenario=load_preset("no-obstacles"), episodes=episodes, seed=seed,
                   eval_every=0)  # fmt: skip


def until(executor: LocalExecutor, run_id: int, kind: type[RunEvent], timeout_s: float = 60.0) -> list[ExecutorEvent]:
    """Poll until `run_id` reports an event of `kind`; returns everything seen for that run."""
    seen: list[ExecutorEvent] = []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for event in executor.poll(0.2):
            if event[0] == run_id:
                seen.append(event)
                if isinstance(event[1], kind):
                    return seen
    seen_kinds = [type(e).__name__ for _, e in seen]
    raise AssertionError(f"run {run_id} sent no {kind.__name__} within {timeout_s} s; saw {seen_kinds}")


def started_pid(events: list[ExecutorEvent]) -> int:
    return next(e.pid for _, e in events if isinstance(e, Started))


@pytest.fixture
def make_executor():
    made: list[LocalExecutor] = []

    def make(**kwargs) -> LocalExecutor:
        made.append(LocalExecutor(batch=5, grace_s=2.0, **kwargs))
        return made[-1]

    yield make
    for executor in made:
        executor.shutdown(2.0)


def test_a_worker_whose_run_is_done_trains_the_next_run_in_the_same_process(make_executor) -> None:
    executor = make_executor(reuse_runs=5)
    executor.submit(1, run_spec(seed=1), None)
    first = until(executor, 1, Exited)
    assert [type(e) for _, e in first].count(Done) == 1
    assert first[-1][1].finished is True
    assert executor.running == set()

    executor.submit(2, run_spec(seed=2), None)
    second = until(executor, 2, Exited)
    assert started_pid(second) == started_pid(first)
    assert any(isinstance(e, Done) for _, e in second)


def test_reuse_runs_1_gives_every_run_a_fresh_process(make_executor) -> None:
    executor = make_executor(reuse_runs=1)
    executor.submit(1, run_spec(seed=1), None)
    first = until(executor, 1, Exited)
    assert first[-1][1].exitcode == 0
    executor.submit(2, run_spec(seed=2), None)
    second = until(executor, 2, Exited)
    assert started_pid(second) != started_pid(first)


def test_the_last_run_of_a_process_ends_it(make_executor) -> None:
    executor = make_executor(reuse_runs=2)
    executor.submit(1, run_spec(seed=1), None)
    pid = started_pid(until(executor, 1, Exited))
    executor.submit(2, run_spec(seed=2), None)
    second = until(executor, 2, Exited)
    assert second[-1][1].exitcode == 0  # its second run was its last: the process itself has ended
    executor.submit(3, run_spec(seed=3), None)
    assert started_pid(until(executor, 3, Exited)) != pid


def test_a_warm_worker_killed_mid_run_reports_an_unfinished_exit(make_executor, process_gate: Gate) -> None:
    executor = make_executor(reuse_runs=5)
    executor.submit(1, run_spec(seed=1), None)
    until(executor, 1, Exited)
    process_gate.hold(10)  # the second run is held mid-run (tests/gates.py)
    executor.submit(2, run_spec(episodes=20, seed=2), None)
    pid = started_pid(until(executor, 2, Started))
    assert process_gate.wait_held(10) == [pid]
    os.kill(pid, signal.SIGKILL)
    exited = until(executor, 2, Exited)[-1][1]
    assert exited.finished is False
    assert "SIGKILL" in exited.reason


def test_a_cancelled_run_ends_its_process_and_is_not_reused(make_executor, process_gate: Gate) -> None:
    executor = make_executor(reuse_runs=5)
    process_gate.hold(10)  # held mid-run until cancelled (tests/gates.py)
    executor.submit(1, run_spec(episodes=20), None)
    pid = started_pid(until(executor, 1, Started))
    assert process_gate.wait_held(10) == [pid]
    executor.cancel(1)
    events = until(executor, 1, Exited)
    assert [type(e) for _, e in events][-2:] == [Stopped, Exited]
    assert events[-1][1].exitcode == 0
    executor.submit(2, run_spec(), None)
    assert started_pid(until(executor, 2, Started)) != pid


def test_an_idle_warm_worker_leaves_after_its_idle_time(make_executor) -> None:
    executor = make_executor(reuse_runs=5, idle_s=0.5)
    executor.submit(1, run_spec(), None)
    pid = started_pid(until(executor, 1, Exited))
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and pid_alive(pid):
        executor.poll(0.2)
    assert not pid_alive(pid)
