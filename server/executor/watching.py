"""Watching a run from inside its worker: recording an episode now and then, and sending it without waiting.

The executor tells a worker that its run is watched with {"watch": bool, "run_id"} on the worker's duplex
pipe; `Inbox` reads those between episodes (a poll of the pipe, microseconds) and keeps anything else for the
worker's main loop. While watched, `RunWatcher` asks `execute` to record one episode at most every
`FRAME_EVERY_S` seconds (the viewer plays them at real time, so more would only be dropped), and hands each
to `FrameSender`: a thread with a slot for one frame, which a newer frame replaces, sending on a pipe of its
own. Training never waits for a viewer: a slow reader only means older frames are dropped.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections import deque
from dataclasses import asdict
from multiprocessing.connection import Connection
from typing import Any

from learners.training import EpisodePoint
from sim.episode import EpisodeResult

FRAME_EVERY_S = 1.0


class Inbox:
    """The worker's side of its pipe from the executor: assignments, and watch messages in between."""

    def __init__(self, conn: Connection) -> None:
        self.conn = conn
        self._kept: deque[Any] = deque()
        self.watched: dict[int, bool] = {}

    def next_assignment(self) -> dict[str, Any] | None:
        """The next run (None: exit); watch messages that arrive between runs are noted on the way."""
        while True:
            message = self._kept.popleft() if self._kept else self.conn.recv()
            if not self._note(message):
                return message

    def poll_watch(self) -> None:
        """Read whatever arrived without waiting; anything but a watch message is kept for next_assignment."""
        while self.conn.poll():
            message = self.conn.recv()
            if not self._note(message):
                self._kept.append(message)

    def _note(self, message: Any) -> bool:
        if isinstance(message, dict) and "watch" in message:
            self.watched[int(message["run_id"])] = bool(message["watch"])
            return True
        return False


class FrameSender:
    """Sends frames on their own pipe from a thread; holds one at most (the newest), so it never blocks."""

    def __init__(self, conn: Connection) -> None:
        self.conn = conn
        self._slot: dict[str, Any] | None = None
        self._cv = threading.Condition()
        self._closed = False
        self._thread = threading.Thread(target=self._main, name="evonav-frames", daemon=True)
        self._thread.start()

    def offer(self, frame: dict[str, Any]) -> None:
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


class RunWatcher:
    """learners.training.EpisodeWatcher for one run of this worker."""

    def __init__(self, run_id: int, inbox: Inbox, sender: FrameSender, every_s: float = FRAME_EVERY_S) -> None:
        self.run_id = run_id
        self.inbox = inbox
        self.sender = sender
        self.every_s = every_s
        self._next = 0.0

    def wants_episode(self) -> bool:
        self.inbox.poll_watch()
        return self.inbox.watched.get(self.run_id, False) and time.monotonic() >= self._next

    def episode(self, point: EpisodePoint, result: EpisodeResult) -> None:
        self._next = time.monotonic() + self.every_s
        with contextlib.suppress(Exception):  # a frame is a courtesy: it must never fail the run
            self.sender.offer(
                {
                    "run_id": self.run_id,
                    "episode": point.episode,
                    "point": asdict(point),
                    "summary": result.summary(),
                    "trajectory": result.trajectory,
                }
            )
