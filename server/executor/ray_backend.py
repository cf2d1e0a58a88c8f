"""The Ray executor: every run is a Ray task, on this machine or across a Ray cluster, through the local one's contract.

The contract is the Executor protocol (protocol.py) and its events (events.py): `submit`, `cancel` (a
cooperative flag, then `ray.cancel(force=True)` after the grace period), `kill`, `watch` (the live view's flag:
frames, the newest only, while it is set), `poll(timeout, wake) -> events`, `shutdown`, `running`, `keep_spares`.
As with the local executor, `poll` reports `Exited` after every event a run's task sent; `finished` is False
when the task ended without a last word (its Ray worker process was killed, its node died, it ran out of memory),
and the supervisor resumes it from its checkpoint. Ray's own task retries are off (max_retries=0): a retry from the
start would redo what the checkpoint saved.

A thread of the executor long-polls the relay actor (server/executor/ray_run.py) and watches the tasks; `poll`
waits on a pipe that thread writes to, together with the supervisor's doorbell, so commands are not delayed.
"""

from __future__ import annotations

import contextlib
import logging
import os
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from multiprocessing.connection import wait
from typing import Any

from learners.running import gate
from learners.running.training import RunSpec
from server.executor import ray_run
from server.executor.events import ExecutorEvent, Exited, RunEvent, ends_run

log = logging.getLogger(__name__)

PUMP_WAIT_S = 0.25  # the longest the relay is waited on before the tasks are looked at again
PROJECT_PACKAGES = ("sim", "learners", "server")


@dataclass
class _Task:
    run_id: int
    token: int
    ref: Any
    next_seq: int = 0
    held: dict[int, list[RunEvent]] = field(default_factory=dict)  # arrived early, by seq
    finished: bool = False  # said its last word (Done, Failed or Stopped)
    kill_at: float | None = None
    force_cancelled: bool = False


class RayExecutor:
    def __init__(
        self,
        *,
        address: str | None = None,
        cpus: int = 2,
        batch: int = 25,
        grace_s: float = 5.0,
        nice: int = 0,
        ship_code: bool | None = None,
    ) -> None:
        import ray

        self._ray = ray
        self._batch = batch
        self._grace_s = grace_s
        self._nice = nice
        self._owns_ray = not ray.is_initialized()
        if self._owns_ray:
            # Nothing leaves this machine: Ray's usage statistics are off unless the deployment says otherwise.
            os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
            kwargs: dict[str, Any] = {"namespace": "evonav", "log_to_driver": False, "logging_level": logging.WARNING}
            runtime_env: dict[str, Any] = {}
            if os.environ.get(gate.ENV):
                # The test harness's gate (learners/running/gate.py) reaches the tasks as it reaches local workers:
                # Ray's worker processes are the cluster's, started without the server's environment.
                runtime_env["env_vars"] = {gate.ENV: os.environ[gate.ENV]}
            if address and (ship_code is None or ship_code):
                # A cluster's nodes have evonav's dependencies; its own code goes with the job, so every node runs
                # exactly the server's version of it.
                runtime_env |= {
                    "py_modules": [_package_dir(name) for name in PROJECT_PACKAGES],
                    "excludes": ["__pycache__", "*.pyc"],
                }
            if runtime_env:
                kwargs["runtime_env"] = runtime_env
            if address:
                ray.init(address=address, **kwargs)
            else:
                # "local": a Ray of our own, even when a cluster started with `ray start` runs on this machine.
                ray.init(address="local", num_cpus=cpus, include_dashboard=False, **kwargs)
        self._relay = ray.remote(num_cpus=0, max_concurrency=1000)(ray_run.Relay).remote()
        self._train = ray.remote(num_cpus=1, max_retries=0)(ray_run.train)
        self._lock = threading.Lock()
        self._tasks: dict[int, _Task] = {}  # by token: submitted, not yet seen to end
        self._busy: dict[int, _Task] = {}  # by run id: training (no terminal message yet)
        self._outbox: list[ExecutorEvent] = []
        self._ready_r, self._ready_w = os.pipe()
        os.set_blocking(self._ready_r, False)
        os.set_blocking(self._ready_w, False)
        self._next_token = 1
        self._closing = threading.Event()
        self._pump_thread = threading.Thread(target=self._pump, name="evonav-ray-events", daemon=True)
        self._pump_thread.start()

    # -- the contract ---------------------------------------------------------------------------------------

    def submit(self, run_id: int, spec: RunSpec, checkpoint: dict[str, Any] | None) -> int:
        """Start `run_id` as a Ray task. Returns 0: the worker's pid comes with its `started` event."""
        with self._lock:
            if run_id in self._busy:
                raise RuntimeError(f"run {run_id} is already running")
            token = self._next_token
            self._next_token += 1
            spec_json = spec.model_dump_json()
            ref = self._train.remote(self._relay, token, run_id, spec_json, checkpoint, self._batch, self._nice)
            task = _Task(run_id, token, ref)
            self._tasks[token] = task
            self._busy[run_id] = task
        return 0

    def cancel(self, run_id: int, grace_s: float | None = None) -> None:
        """Ask the run's task to stop; cancel it by force when it has not stopped after the grace period."""
        with self._lock:
            task = self._busy.get(run_id)
            if task is None:
                return
            deadline = time.monotonic() + (self._grace_s if grace_s is None else grace_s)
            task.kill_at = deadline if task.kill_at is None else min(task.kill_at, deadline)
        self._relay.set_flag.remote(task.token, "stop", True)

    def watch(self, run_id: int, watched: bool) -> None:
        """Tell the run's task whether someone watches it: frames (the newest only) flow only while watched."""
        with self._lock:
            task = self._busy.get(run_id)
        if task is not None:
            self._relay.set_flag.remote(task.token, "watched", watched)

    def kill(self, run_id: int) -> None:
        with self._lock:
            task = self._busy.get(run_id)
        if task is not None:
            self._force_cancel(task)

    def poll(self, timeout: float, wake: Sequence[int] = ()) -> list[ExecutorEvent]:
        """Events of all runs, waiting at most `timeout` s for the first (or for one of `wake` to be ready)."""
        self._enforce_deadlines()
        with self._lock:
            waiting = not self._outbox
        if waiting:
            wait([self._ready_r, *wake], timeout)
        with contextlib.suppress(BlockingIOError):
            while os.read(self._ready_r, 4096):
                pass
        with self._lock:
            events, self._outbox = self._outbox, []
        return events

    def shutdown(self, grace_s: float) -> list[ExecutorEvent]:
        """Stop every task (cooperatively, then by force), returning what they sent meanwhile; leave Ray."""
        for run_id in list(self.running):
            self.cancel(run_id, grace_s)
        events: list[ExecutorEvent] = []
        deadline = time.monotonic() + grace_s + 10.0  # a forced cancel takes a moment to be reported
        while self._tasks and time.monotonic() < deadline:
            events.extend(self.poll(0.1))
        self._closing.set()
        self._pump_thread.join(PUMP_WAIT_S + 5.0)
        events.extend(self.poll(0))
        with self._lock:
            for task in self._tasks.values():  # never reported to end: say so, as the local executor would
                events.append((task.run_id, Exited(task.finished, "stopped with the server")))
            self._tasks.clear()
            self._busy.clear()
        self._ray.kill(self._relay)
        if self._owns_ray:
            self._ray.shutdown()
        os.close(self._ready_r)
        os.close(self._ready_w)
        return events

    # -- state ----------------------------------------------------------------------------------------------

    @property
    def running(self) -> set[int]:
        """Runs whose tasks are training (a task that has reported its end no longer counts)."""
        with self._lock:
            return set(self._busy)

    def keep_spares(self, n: int) -> None:
        """Nothing to do: Ray keeps (and reuses) its own worker processes."""

    # -- internals ------------------------------------------------------------------------------------------

    def _pump(self) -> None:
        ray = self._ray
        while not self._closing.is_set():
            with self._lock:
                refs = {task.ref: task for task in self._tasks.values()}
            ended: list[Any] = []
            if refs:
                ended, _ = ray.wait(list(refs), num_returns=len(refs), timeout=0)
            try:
                # Tasks seen to end before this drain had every event acknowledged by the relay: it returns them.
                batches, frames = ray.get(self._relay.drain.remote(0 if ended else PUMP_WAIT_S))
            except Exception:
                if self._closing.is_set():
                    return
                log.exception("the Ray event relay failed; retrying")
                time.sleep(1.0)
                continue
            with self._lock:
                for token, seq, events in batches:
                    self._accept(token, seq, events)
                for token, (_, frame) in frames.items():
                    task = self._tasks.get(token)
                    if task is not None and not task.finished:
                        self._outbox.append((task.run_id, frame))
                for ref in ended:
                    self._end(refs[ref])
                ready = bool(self._outbox)
            if ready:
                with contextlib.suppress(BlockingIOError):  # a full pipe is ringing already
                    os.write(self._ready_w, b"x")

    def _accept(self, token: int, seq: int, events: list[RunEvent]) -> None:
        task = self._tasks.get(token)
        if task is None:
            return  # an attempt that has been reported to end: nothing of it may count now
        task.held[seq] = events
        while task.next_seq in task.held:
            for event in task.held.pop(task.next_seq):
                if ends_run(event) and not task.finished:
                    task.finished = True  # its slot is free now
                    if self._busy.get(task.run_id) is task:
                        del self._busy[task.run_id]
                self._outbox.append((task.run_id, event))
            task.next_seq += 1

    def _end(self, task: _Task) -> None:
        reason = "the task returned"
        try:
            self._ray.get(task.ref, timeout=0)
        except self._ray.exceptions.TaskCancelledError:
            reason = "its Ray task was cancelled by force"
        except self._ray.exceptions.WorkerCrashedError:
            reason = "the Ray worker process died (killed, or out of memory)"
        except self._ray.exceptions.RayError as e:
            reason = f"Ray: {type(e).__name__}: {str(e).strip().splitlines()[0] if str(e).strip() else ''}"
        if task.held:
            log.warning("run %s: %d event batches lost in transit", task.run_id, len(task.held))
        self._tasks.pop(task.token, None)
        if self._busy.get(task.run_id) is task:
            del self._busy[task.run_id]
        self._relay.forget.remote(task.token)
        self._outbox.append((task.run_id, Exited(task.finished, reason)))

    def _force_cancel(self, task: _Task) -> None:
        if not task.force_cancelled:
            task.force_cancelled = True
            self._ray.cancel(task.ref, force=True)

    def _enforce_deadlines(self) -> None:
        now = time.monotonic()
        with self._lock:
            late = [t for t in self._busy.values() if t.kill_at is not None and now >= t.kill_at]
        for task in late:
            log.warning("run %s did not stop within its grace period; cancelling its Ray task", task.run_id)
            task.kill_at = None
            self._force_cancel(task)


def _package_dir(name: str) -> str:
    import importlib

    module = importlib.import_module(name)
    return os.path.dirname(module.__file__ or "")
