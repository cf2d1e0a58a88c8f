"""The supervisor thread: starts queued runs in worker processes, records their events, restarts the fallen.

One thread owns the executor and is the database's event pump. Each turn it takes commands from the API
(wake up, cancel runs, forget deleted runs), fills free worker slots with queued runs, waits for worker events
(or a command) and records everything that arrived in one transaction. When a run has ended, the free slot is
filled before that end is recorded, so the worker does not wait for the write. Keeping all of this in one thread
means a run's events are applied in order and a slot is never handed out twice.

Nothing a worker sent is ever dropped while the server runs. When a write fails (a full disk, a read-only or
locked file, a database server gone), the events stay held here, in order, and the supervisor stops reading
the workers: their pipes fill and they pause (back-pressure; a Ray executor keeps its events in memory instead).
It tries again, every second or few, until the write goes through, then carries on by itself. Meanwhile the
database's WriteHealth (server/db/write_health.py) says why, for /api/health and every waiting experiment, and
the log says it once per change of state. Only a server that stops gives up what it holds: those runs are still
`running` in the database, so the next start resumes them from their last stored checkpoint and produces the
rest again.

A database that is no longer this server's (the SQLite file removed or replaced, PostgreSQL's one-server lock
taken by another server while the connection was lost) is a reason to stop: `guard` raises DatabaseLost, the
supervisor writes nothing more, stops its workers and tells the application (`on_fatal`) to stop serving.
"""

from __future__ import annotations

import contextlib
import logging
import os
import queue
import select
import threading
import time
from collections.abc import Callable, Collection, Iterable
from dataclasses import dataclass, field

from sqlalchemy.exc import DBAPIError

from server.db.base import utcnow
from server.db.lock import DatabaseLost, DatabaseStillUnavailable
from server.db.write_health import WriteHealth
from server.executor.events import ExecutorEvent, Exited, Frame, ends_attempt
from server.executor.protocol import Executor
from server.executor.recorder import CANCEL, SHUTDOWN, Recorder

log = logging.getLogger(__name__)

POLL_S = 0.25
RETRY_PAUSE_S = 1.0
# A write that failed is tried again after this long, doubling up to the longest (a full disk is not freed in a
# millisecond, and retrying a broken database in a loop would only fill the log).
RETRY_FIRST_S = 0.5
RETRY_LONGEST_S = 4.0
GUARD_EVERY_S = 1.0  # how often the database is checked to still be this server's when nothing is written
# Progress (curve points, evaluations, checkpoints) is written at most this long after it arrives, many events
# per transaction; a run's end is written at once. Holding points back loses nothing if the server dies: a run
# resumes from its last stored checkpoint, and every point after it is produced again.
COALESCE_S = 0.5


@dataclass(frozen=True)
class _Cancel:
    run_ids: tuple[int, ...]


@dataclass(frozen=True)
class _Watch:
    run_id: int
    watched: bool


@dataclass(frozen=True)
class _Forget:
    run_ids: tuple[int, ...]
    done: threading.Event = field(default_factory=threading.Event)


class Supervisor:
    def __init__(
        self,
        recorder: Recorder,
        executor: Executor,
        *,
        workers: int,
        grace_s: float,
        frames: Callable[[int, Frame], None] | None = None,
        guard: Callable[[], None] | None = None,
        on_fatal: Callable[[str], None] | None = None,
    ) -> None:
        self.recorder = recorder
        self.health: WriteHealth = recorder.db.health
        self._guard = guard  # raises DatabaseLost when the database is no longer ours
        self._guarded_at = 0.0
        self._on_fatal = on_fatal
        self.fatal: str | None = None  # why the supervisor stopped for good
        self._frames = frames  # where watched runs' recorded episodes go (the live view); never stored
        self._watched: set[int] = set()
        self.executor = executor
        self.workers = workers
        self.grace_s = grace_s
        self._commands: queue.SimpleQueue[_Cancel | _Forget | _Watch] = queue.SimpleQueue()
        self._doorbell_r, self._doorbell_w = os.pipe()
        os.set_blocking(self._doorbell_w, False)
        os.set_blocking(self._doorbell_r, False)
        self._stop_reasons: dict[int, str] = {}
        self._pending: list[ExecutorEvent] = []  # received, not yet written
        self._pending_since = 0.0
        self._held: list[ExecutorEvent] = []  # a write of these failed: nothing more is read until they are written
        self._retry_in = RETRY_FIRST_S
        self._look_for_work = True  # set when a slot frees or runs are queued; cleared when we have looked
        self._backlog = False  # more runs queued than there were free slots, last time we looked
        self._doorbell_lock = threading.Lock()
        self._doorbell_closed = False
        self._stopping = threading.Event()
        self._thread = threading.Thread(target=self._main, name="evonav-supervisor", daemon=True)
        self.recovered = 0

    # -- what the API calls (any thread) --------------------------------------------------------------------

    def start(self) -> None:
        self.recovered = self.recorder.recover()
        self._thread.start()

    def wake(self) -> None:
        """New runs are queued."""
        self._look_for_work = True
        self._ring()

    def cancel(self, run_ids: Iterable[int]) -> None:
        """Stop these runs (they are already marked cancelled-to-be in the database); returns at once."""
        self._commands.put(_Cancel(tuple(run_ids)))
        self._ring()

    def watch(self, run_id: int, watched: bool) -> None:
        """Someone watches this run (or no longer does): its worker records episodes for the live view."""
        self._commands.put(_Watch(run_id, watched))
        self._ring()

    def forget(self, run_ids: Iterable[int], timeout: float = 10.0) -> None:
        """These runs were deleted: kill their workers now and drop whatever they still send."""
        command = _Forget(tuple(run_ids))
        self._commands.put(command)
        self._ring()
        if self._thread.is_alive():
            command.done.wait(timeout)

    def stop(self) -> None:
        """Stop every worker cooperatively (their runs resume at the next start), then end the thread."""
        self._stopping.set()
        self._ring()
        self._thread.join(self.grace_s + 15.0)
        with self._doorbell_lock:  # no API thread may write to a closed (and maybe reused) descriptor
            self._doorbell_closed = True
            os.close(self._doorbell_r)
            os.close(self._doorbell_w)

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    # -- the thread -----------------------------------------------------------------------------------------

    def _main(self) -> None:
        while not self._stopping.is_set():
            try:
                self._turn()
            except DatabaseLost as lost:
                self._lose(str(lost))
            except (DBAPIError, DatabaseStillUnavailable) as e:
                # Reading failed too (the database server is gone): the same state as a failed write.
                self._stalled(e, held=0)
                self._pause()
            except Exception:
                log.exception("supervisor turn failed; carrying on")
                time.sleep(RETRY_PAUSE_S)
        self._shut_down()

    def _turn(self) -> None:
        self._handle_commands()
        if self._check_guard() and not self._held and self._unreachable():
            self._wrote()  # it answers again, and nothing waits to be written (an idle server): that was all
        if self._held:
            # Back-pressure: no new events while these wait; workers pause once their pipes are full.
            self._pause()
            if not self._stopping.is_set():
                self._record(self._held)
            return
        self._fill_slots()
        timeout = POLL_S
        if self._pending:
            timeout = max(0.0, min(POLL_S, self._pending_since + COALESCE_S - time.monotonic()))
        events = self.executor.poll(timeout, wake=[self._doorbell_r])
        self._drain_doorbell()
        if any(isinstance(e, Frame) for _, e in events):
            events = self._hand_frames(events)
        if events and not self._pending:
            self._pending_since = time.monotonic()
        self._pending.extend(events)
        urgent = any(ends_attempt(e) for _, e in events)
        if self._pending and (urgent or time.monotonic() >= self._pending_since + COALESCE_S):
            if urgent:
                # A worker whose run just ended gets its next run now, before that end is written: writing it
                # (the run's last points, its final metrics) took 15-30 ms, a worker's idle time at every run.
                # The events stay pending until then, so nothing that goes wrong here can lose them.
                self._look_for_work = True
                with contextlib.suppress(DBAPIError):  # the database is gone: the write says so, and waits
                    self._fill_slots({run_id for run_id, e in self._pending if ends_attempt(e)})
            pending, self._pending = self._pending, []
            self._record(pending)

    def _check_guard(self, force: bool = False) -> bool:
        """Check that the database is still ours (once a second); True when it was checked and is."""
        if self._guard is None or not (force or time.monotonic() >= self._guarded_at + GUARD_EVERY_S):
            return False
        self._guard()
        self._guarded_at = time.monotonic()
        return True

    def _unreachable(self) -> bool:
        stall = self.health.stall
        return stall is not None and stall.reason == "unreachable"

    def _pause(self) -> None:
        """Wait before the next try (a command or a stop ends the wait early), a little longer each time."""
        self.executor.keep_spares(0)
        ready = select_wait(self._doorbell_r, self._retry_in)
        if ready:
            self._drain_doorbell()
        self._retry_in = min(RETRY_LONGEST_S, self._retry_in * 2)

    def _stalled(self, error: BaseException, held: int) -> None:
        stall, news = self.health.failed(error)
        if news:
            log.error(
                "%s; holding %d worker events and pausing the workers until it can (trying again every few seconds)",
                stall.describe(),
                held,
                exc_info=error if stall.reason == "error" else None,
            )

    def _wrote(self) -> None:
        self._retry_in = RETRY_FIRST_S
        ended = self.health.recovered()
        if ended is not None:
            log.warning(
                "the database writes again after %.0f s (it could not: %s); carrying on",
                (utcnow() - ended.since).total_seconds(),
                ended.reason,
            )

    def _lose(self, message: str) -> None:
        """The database is not ours any more: write nothing, stop the workers, stop the server."""
        if self.fatal is not None:
            return
        self.fatal = message
        log.critical("%s; stopping the server without writing anything more", message)
        self._held, self._pending = [], []
        self._stopping.set()
        if self._on_fatal is not None:
            self._on_fatal(message)

    def _handle_commands(self) -> None:
        while True:
            try:
                command = self._commands.get_nowait()
            except queue.Empty:
                return
            if isinstance(command, _Watch):
                if command.watched:
                    self._watched.add(command.run_id)
                else:
                    self._watched.discard(command.run_id)
                if command.run_id in self.executor.running:
                    self._tell_watch(command.run_id, command.watched)
            elif isinstance(command, _Cancel):
                for run_id in command.run_ids:
                    if run_id in self.executor.running:
                        self._stop_reasons[run_id] = CANCEL
                        self.executor.cancel(run_id)
            else:
                for run_id in command.run_ids:
                    if run_id in self.executor.running:
                        self._stop_reasons[run_id] = CANCEL
                        self.executor.kill(run_id)
                command.done.set()

    def _fill_slots(self, ending: Collection[int] = ()) -> None:
        """Start queued runs in the free slots; `ending`: runs that ended but whose end is not written yet."""
        if not self._look_for_work:
            self.executor.keep_spares(1 if self._backlog else 0)
            return
        free = max(0, self.workers - len(self.executor.running))
        # When this fails (the database is gone), we look again next time.
        ids = self.recorder.queued(free + 1, ending=ending)
        self._look_for_work = False
        self._backlog = len(ids) > free
        for run_id in ids[:free]:
            try:
                assignment = self.recorder.claim(run_id)
            except DBAPIError as e:
                self._stalled(e, held=len(self._pending))
                self._look_for_work = True  # try again next turn; the run is still queued (nothing was written)
                self._pause()
                return
            self._wrote()
            if assignment is None:
                continue  # cancelled or deleted since we looked
            try:
                self.executor.submit(run_id, assignment.spec, assignment.checkpoint)
            except Exception:
                log.exception("could not start a worker for run %s; it stays queued", run_id)
                self.recorder.unclaim(run_id)
                self._look_for_work = True
                time.sleep(RETRY_PAUSE_S)
                break
            if run_id in self._watched:
                self._tell_watch(run_id, True)
        # With runs still waiting, a spare worker imports the simulator while the others train, so the next run
        # starts without the import's second of delay. Without a backlog, an idle server holds no extra process.
        self.executor.keep_spares(1 if self._backlog else 0)

    def _tell_watch(self, run_id: int, watched: bool) -> None:
        # Watching is a courtesy to the live view: whatever goes wrong with it must not touch the run.
        try:
            self.executor.watch(run_id, watched)
        except Exception:
            log.exception("could not tell run %s's worker that it is %swatched", run_id, "" if watched else "not ")

    def _hand_frames(self, events: list[ExecutorEvent]) -> list[ExecutorEvent]:
        """Frames go to the live view at once (it keeps the latest per run); the rest is recorded."""
        rest = []
        for run_id, event in events:
            if not isinstance(event, Frame):
                rest.append((run_id, event))
            elif self._frames is not None:
                try:
                    self._frames(run_id, event)
                except Exception:
                    log.exception("the live view refused a frame of run %s", run_id)
        return rest

    def _record(self, events: list[ExecutorEvent]) -> bool:
        """Write `events` in one transaction; if that fails, hold them (in order) to try again. True: written."""
        if self.fatal is not None:
            return False  # not our database any more: nothing is written to it
        try:
            self.recorder.apply(events, self._stop_reasons)
        except DatabaseLost:
            raise
        except Exception as e:
            # A bug fails the same way each time: held and retried as well (and said once, with its traceback),
            # since skipping events would leave holes that later events paper over.
            self._held = events
            self._stalled(e, held=len(events))
            return False
        self._held = []
        self._wrote()
        for run_id, event in events:
            if ends_attempt(event) and len(self.executor.running) < self.workers:
                # A slot is free (and a died run may be queued again). With every slot busy (its worker was
                # given its next run before this was written), the next run's end looks.
                self._look_for_work = True
            if isinstance(event, Exited):
                self._stop_reasons.pop(run_id, None)
        return True

    def _shut_down(self) -> None:
        for run_id in self.executor.running:
            self._stop_reasons.setdefault(run_id, SHUTDOWN)
        self.executor.keep_spares(0)
        events = self._held + self._pending + self.executor.shutdown(self.grace_s)
        self._held, self._pending = [], []
        if not events or self.fatal is not None:
            return
        try:
            with contextlib.suppress(DBAPIError, DatabaseStillUnavailable):  # then the write fails, or not
                self._check_guard(force=True)
            written = self._record(events)
        except DatabaseLost as lost:
            log.critical("%s; the last worker events are not written", lost)
            return
        if not written:
            # Safe to give up: their runs are still `running` in the database, so the next start resumes each
            # from its last stored checkpoint and produces everything after it again.
            log.error(
                "could not record the last %d worker events while stopping; their runs resume from their "
                "last stored checkpoints at the next start",
                len(events),
            )

    def _ring(self) -> None:
        with self._doorbell_lock:
            if self._doorbell_closed:
                return
            with contextlib.suppress(BlockingIOError):  # a full pipe is ringing already
                os.write(self._doorbell_w, b"x")

    def _drain_doorbell(self) -> None:
        try:
            while os.read(self._doorbell_r, 4096):
                pass
        except BlockingIOError:
            pass


def select_wait(fd: int, timeout: float) -> bool:
    """Wait up to `timeout` s for `fd` to be readable (the doorbell rings: a command, or stop)."""
    ready, _, _ = select.select([fd], [], [], timeout)
    return bool(ready)
