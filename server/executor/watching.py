"""Watching a run from inside its worker: recording an episode now and then, and sending it without waiting.

The executor tells a worker that its run is watched with a `SetWatched` on the worker's duplex pipe; the
worker's `Inbox` (inbox.py) reads those between episodes, at most every `LOOK_EVERY_S` (a poll of the pipe is a
system call, a few microseconds: per episode, 1-2% of a fast learner's time, for news that comes once a viewing).
While watched, `RunWatcher` asks `execute` to record one episode at most every `FRAME_EVERY_S` seconds (the
viewer plays them at real time, so more would only be dropped), and hands each, as a `Frame`, to `FrameSender`: a
thread with a slot for one frame, which a newer frame replaces, sending on a pipe of its own. Training never
waits for a viewer: a slow reader only means older frames are dropped.
"""

from __future__ import annotations

import contextlib
import threading
import time
from multiprocessing.connection import Connection

from learners.running.events import EpisodePoint
from server.executor.events import Frame
from server.executor.inbox import Inbox
from sim.episode import EpisodeResult

FRAME_EVERY_S = 1.0
LOOK_EVERY_S = 0.1  # how soon a worker notices that its run is watched (or no longer is)


class FrameSender:
    """Sends frames on their own pipe from a thread; holds one at most (the newest), so it never blocks."""

    def __init__(self, conn: Connection) -> None:
        self.conn = conn
        self._slot: Frame | None = None
        self._cv = threading.Condition()
        self._closed = False
        self._thread = threading.Thread(target=self._main, name="evonav-frames", daemon=True)
        self._thread.start()

    def offer(self, frame: Frame) -> None:
        with self._cv:
            self._slot = frame
            self._cv.notify()

    def close(self) -> None:
        with self._cv:
            self._closed = True
            self._cv.notify()
        self._thread.join(1.0)

    def _main(self) -> None:
        while True:
            with self._cv:
                self._cv.wait_for(lambda: self._slot is not None or self._closed)
                if self._closed:
                    return
                frame, self._slot = self._slot, None
            try:
                self.conn.send(frame)
            except (OSError, ValueError):
                return  # the server is gone, or closed its end: nobody watches


class Pacer:
    """One recorded episode at most every `every_s` seconds, while `watched()` says so."""

    def __init__(self, every_s: float = FRAME_EVERY_S) -> None:
        self.every_s = every_s
        self._next = 0.0

    def due(self, watched: bool) -> bool:
        return watched and time.monotonic() >= self._next

    def recorded(self) -> None:
        self._next = time.monotonic() + self.every_s


class RunWatcher:
    """learners.running.training.EpisodeWatcher for one run of a local worker."""

    def __init__(self, run_id: int, inbox: Inbox, sender: FrameSender, every_s: float = FRAME_EVERY_S) -> None:
        self.run_id = run_id
        self.inbox = inbox
        self.sender = sender
        self.pacer = Pacer(every_s)
        self._look_at = 0.0

    def wants_episode(self) -> bool:
        now = time.monotonic()
        if now >= self._look_at:
            self._look_at = now + LOOK_EVERY_S
            self.inbox.poll_watch()
        return self.pacer.due(self.inbox.watched.get(self.run_id, False))

    def episode(self, point: EpisodePoint, result: EpisodeResult) -> None:
        self.pacer.recorded()
        with contextlib.suppress(Exception):  # a frame is a courtesy: it must never fail the run
            self.sender.offer(Frame.of(self.run_id, point, result))
