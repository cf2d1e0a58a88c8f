"""The local executor: worker processes, one run at a time each, at most `workers` at once, one pipe each.

The contract is the Executor protocol (protocol.py) and its events (events.py): `submit`, `cancel` (a
cooperative flag, then a hard kill after a grace period), `poll() -> events`, `shutdown`. `poll` also reports
`Exited` when a worker's process has ended, after every message it sent: `finished` is False when it died
without a last word (kill -9, out of memory), which is how the supervisor knows to resume the run from its
checkpoint.

Watching (the live view, server/live): `watch(run_id, watched)` tells the run's worker, over its pipe, that
someone watches the run; the worker then records an episode at most every second and sends it on a second,
frames-only pipe, holding one frame at most (a newer one replaces it), so training never waits. `poll`
returns the newest `Frame` of each worker; frames are never stored: the supervisor hands them to the live
view. A run that starts while watched is told at once (the supervisor calls `watch` again after `submit`).

Why pipes and not one shared multiprocessing.Queue: a worker killed while it holds the queue's write lock
would block every other worker forever. A pipe belongs to one worker; its death is an end-of-file.

How a worker starts (learners/running/worker_start.py): by default, forked from a forkserver that imported the
simulator, the learners and worker.py's modules once, so a new worker costs milliseconds; with `start="spawn"`
(EVONAV_WORKER_START=spawn) a fresh interpreter that imports them itself, about 0.4-0.6 s of CPU, which on a
machine whose cores all train is wall time too. Either way a worker whose run ended with `Done` is kept warm and
given the next run, up to `reuse_runs` runs (1: a fresh process for every run); `poll` reports such a release
as an `Exited` too (finished, no exit code), so for the supervisor a run's end looks the same either way. A
warm worker left idle for `idle_s` seconds exits, so an idle server gives its memory back. A run that stopped
or failed always ends its process. Before any worker is warm, the executor can keep a spare that
has already imported everything and waits for a run.
"""

from __future__ import annotations

import contextlib
import logging
import signal
import time
from collections.abc import Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from multiprocessing.process import BaseProcess
from multiprocessing.synchronize import Event
from typing import Any

from learners.running import worker_start
from learners.running.training import RunSpec
from server.executor import worker
from server.executor.events import Done, ExecutorEvent, Exited, Frame, RunEvent, ends_run
from server.executor.inbox import Assign, SetWatched

log = logging.getLogger(__name__)

SPARE_BACKOFF_S = 30.0


@dataclass
class _Worker:
    process: BaseProcess
    conn: Connection
    stop: Event
    run_id: int | None = None  # None: a spare, waiting for a run
    kill_at: float | None = None
    finished: bool = False  # said its last word (Done, Failed or Stopped)
    conn_open: bool = True
    runs: int = 0  # runs given to this process so far
    last: bool = True  # its current run is its last: it exits after it
    idle_since: float = 0.0
    frames: Connection | None = None  # the worker's frames-only pipe (read end)


class LocalExecutor:
    def __init__(
        self,
        *,
        batch: int = 25,
        grace_s: float = 5.0,
        nice: int = 0,
        reuse_runs: int = 25,
        idle_s: float = 120.0,
        start: str | None = None,
    ) -> None:
        if reuse_runs < 1:
            raise ValueError(f"reuse_runs must be at least 1, got {reuse_runs}")
        # Never a plain fork of this process, which holds threads (uvicorn's, the supervisor's): a forkserver is a
        # fresh interpreter of its own, started now, so the first run does not wait for its imports.
        modules = (*worker_start.TRAINING_MODULES, *worker.MODULES)
        self._ctx = worker_start.context(worker_start.start_method(start), modules)
        worker_start.warm_up(self._ctx)
        self._batch = batch
        self._grace_s = grace_s
        self._nice = nice
        self._reuse_runs = reuse_runs
        self._idle_s = idle_s
        self._busy: dict[int, _Worker] = {}  # training, by run id
        self._exiting: list[_Worker] = []  # said their last word; the process is ending (its slot is free)
        self._spares: list[_Worker] = []  # fresh, waiting for their first run
        self._idle: list[_Worker] = []  # warm: finished a run, waiting for the next
        self._no_spares_until = 0.0

    # -- the contract ---------------------------------------------------------------------------------------

    def submit(self, run_id: int, spec: RunSpec, checkpoint: dict[str, Any] | None) -> int:
        """Start `run_id` in a worker (a warm one or a spare when there is one); returns the worker's pid."""
        if run_id in self._busy:
            raise RuntimeError(f"run {run_id} is already running")
        w = self._take_spare() or self._spawn()
        w.run_id = run_id
        w.runs += 1
        w.last = w.runs >= self._reuse_runs
        self._busy[run_id] = w
        try:
            w.conn.send(Assign(run_id, spec.model_dump_json(), checkpoint, self._batch, w.last))
        except OSError:
            # The process died before it got its run: `poll` will report it as an unfinished exit.
            log.warning("worker %s for run %s died before it started", w.process.pid, run_id)
        assert w.process.pid is not None
        return w.process.pid

    def cancel(self, run_id: int, grace_s: float | None = None) -> None:
        """Ask the run's worker to stop; kill it when it has not stopped after the grace period."""
        w = self._busy.get(run_id)
        if w is None:
            return
        w.stop.set()
        deadline = time.monotonic() + (self._grace_s if grace_s is None else grace_s)
        w.kill_at = deadline if w.kill_at is None else min(w.kill_at, deadline)

    def watch(self, run_id: int, watched: bool) -> None:
        """Tell the run's worker whether someone watches it (frames flow only while watched)."""
        w = self._busy.get(run_id)
        if w is None:
            return
        with contextlib.suppress(OSError):  # it died: `poll` reports that
            w.conn.send(SetWatched(run_id, watched))

    def kill(self, run_id: int) -> None:
        w = self._busy.get(run_id)
        if w is not None and w.process.is_alive():
            w.process.kill()

    def poll(self, timeout: float, wake: Sequence[int] = ()) -> list[ExecutorEvent]:
        """Events from all workers, waiting at most `timeout` s for the first (or for one of `wake` to be ready)."""
        self._enforce_deadlines()
        self._retire_idle()
        workers = list(self._busy.values()) + self._exiting + self._spares + self._idle
        frames = [w.frames for w in workers if w.frames is not None]
        ready = set(
            wait(
                [w.conn for w in workers if w.conn_open] + [w.process.sentinel for w in workers] + frames + list(wake),
                timeout,
            )
        )
        events: list[ExecutorEvent] = []
        for w in workers:
            if w.frames is not None and w.frames in ready:
                events.extend(self._read_frames(w))
            if w.conn_open and w.conn in ready:
                events.extend(self._read(w, limit=1000))
            if w.process.sentinel in ready:
                events.extend(self._read(w, limit=None))  # a dead process sends nothing more: read to the end
                events.extend(self._reap(w))
        return events

    def shutdown(self, grace_s: float) -> list[ExecutorEvent]:
        """Stop every worker (cooperatively, then by force), returning what they sent meanwhile."""
        for run_id in list(self._busy):
            self.cancel(run_id, grace_s)
        self.keep_spares(0)
        self._retire_idle(older_than_s=0.0)
        events: list[ExecutorEvent] = []
        deadline = time.monotonic() + grace_s + 2.0
        while (self._busy or self._exiting or self._spares) and time.monotonic() < deadline:
            events.extend(self.poll(0.1))
        for w in list(self._busy.values()) + self._exiting + self._spares + self._idle:
            w.process.kill()
            events.extend(self._read(w, limit=None))
            events.extend(self._reap(w))
        if self._ctx.get_start_method() == "forkserver":
            worker_start.stop_forkserver()  # reaped here, so its CPU time and its workers' count as this process's
        return events

    # -- state ----------------------------------------------------------------------------------------------

    @property
    def running(self) -> set[int]:
        """Runs whose workers are training (a worker that has reported its end no longer counts)."""
        return set(self._busy)

    def keep_spares(self, n: int) -> None:
        """Have `n` workers ready for the next runs: warm ones count, fresh spares make up the rest.

        0 when nothing is waiting, so an idle server starts no extra process (warm ones leave after `idle_s`).
        """
        n = max(0, n - len(self._idle) - sum(1 for w in self._busy.values() if not w.last))
        while len(self._spares) > n:
            w = self._spares.pop()
            self._retire(w)
            self._exiting.append(w)  # reaped by `poll` when it has gone
        # A spare that died by itself (a broken install, say) is not replaced at once, or forever, every turn.
        while len(self._spares) < n and time.monotonic() >= self._no_spares_until:
            self._spares.append(self._spawn())

    # -- internals ------------------------------------------------------------------------------------------

    def _spawn(self) -> _Worker:
        parent_conn, child_conn = self._ctx.Pipe(duplex=True)
        frames_in, frames_out = self._ctx.Pipe(duplex=False)
        stop = self._ctx.Event()
        process = self._ctx.Process(
            target=worker.main,
            args=(child_conn, stop, self._nice, frames_out),
            name="evonav-worker",
            daemon=True,
        )
        process.start()
        child_conn.close()  # only the child holds its end, so its death is an end-of-file here
        frames_out.close()
        return _Worker(process, parent_conn, stop, frames=frames_in)

    def _read_frames(self, w: _Worker) -> list[ExecutorEvent]:
        """The newest frame the worker sent (older ones waiting behind it are dropped), if its run is current."""
        newest: Frame | None = None
        try:
            while w.frames is not None and w.frames.poll():
                newest = w.frames.recv()
        except (EOFError, OSError):
            self._close_frames(w)
        if newest is None or w.run_id is None or newest.run_id != w.run_id:
            return []
        return [(w.run_id, newest)]

    @staticmethod
    def _close_frames(w: _Worker) -> None:
        if w.frames is not None:
            w.frames.close()
            w.frames = None

    def _take_spare(self) -> _Worker | None:
        while self._idle:
            w = self._idle.pop()  # the most recently used: the others may then time out and free their memory
            if w.process.is_alive():
                return w
            self._reap(w)
        while self._spares:
            w = self._spares.pop(0)
            if w.process.is_alive():
                return w
            self._reap(w)
        return None

    def _retire(self, w: _Worker) -> None:
        try:
            w.conn.send(None)
        except OSError:
            w.process.kill()

    def _read(self, w: _Worker, limit: int | None) -> list[ExecutorEvent]:
        events: list[ExecutorEvent] = []
        while w.conn_open and (limit is None or len(events) < limit):
            try:
                if not w.conn.poll():
                    break
                message: RunEvent = w.conn.recv()
            except (EOFError, OSError):
                # End of file, or a message cut short by the process's death: the worker said all it will.
                w.conn_open = False
                break
            if w.run_id is None:
                continue  # a spare has nothing to say
            run_id = w.run_id
            # Training's events come several to a message, as a list (server/executor/outbox.py); `Done` is last.
            sent = message if isinstance(message, list) else [message]
            events.extend((run_id, event) for event in sent)
            last = sent[-1] if sent else None
            if last is not None and ends_run(last) and not w.finished:
                # Its run is over: the slot is free now, not when the interpreter has finished tearing down.
                w.finished = True
                if self._busy.get(run_id) is w:
                    del self._busy[run_id]
                    done = isinstance(last, Done)
                    if done and not w.last and not w.stop.is_set():
                        self._release(w)
                        events.append((run_id, Exited(finished=True, reason="kept warm for the next run")))
                        break
                    if done and not w.last:
                        self._retire(w)  # it would wait for another run (cancelled as it finished): there is none
                    self._exiting.append(w)
        return events

    def _release(self, w: _Worker) -> None:
        w.run_id, w.finished, w.kill_at, w.idle_since = None, False, None, time.monotonic()
        self._idle.append(w)

    def _retire_idle(self, older_than_s: float | None = None) -> None:
        limit = self._idle_s if older_than_s is None else older_than_s
        now = time.monotonic()
        for w in [w for w in self._idle if now - w.idle_since >= limit]:
            self._idle.remove(w)
            self._retire(w)
            self._exiting.append(w)  # reaped by `poll` when it has gone

    def _reap(self, w: _Worker) -> list[ExecutorEvent]:
        w.process.join(1.0)
        self._close_frames(w)
        if w.conn_open:
            w.conn.close()
            w.conn_open = False
        if w in self._spares:
            self._spares.remove(w)
            log.warning("a spare worker died before it had a run (%s)", _describe(w.process.exitcode))
            self._no_spares_until = time.monotonic() + SPARE_BACKOFF_S
        if w in self._idle:
            self._idle.remove(w)
            log.warning("a warm worker died between runs (%s)", _describe(w.process.exitcode))
        if w in self._exiting:
            self._exiting.remove(w)
        elif w.run_id is not None and self._busy.get(w.run_id) is w:
            del self._busy[w.run_id]
        if w.run_id is None:
            return []
        code = w.process.exitcode
        return [(w.run_id, Exited(finished=w.finished, reason=_describe(code), exitcode=code))]

    def _enforce_deadlines(self) -> None:
        now = time.monotonic()
        for w in self._busy.values():
            if w.kill_at is not None and now >= w.kill_at and w.process.is_alive():
                log.warning("run %s did not stop within its grace period; killing worker %s", w.run_id, w.process.pid)
                w.process.kill()
                w.kill_at = None


def _describe(exitcode: int | None) -> str:
    if exitcode is None:
        return "still running"
    if exitcode < 0:
        try:
            return f"killed by signal {signal.Signals(-exitcode).name}"
        except ValueError:
            return f"killed by signal {-exitcode}"
    return f"exited with code {exitcode}"
