"""What the executor sends a worker on its duplex pipe, and the worker's side of that pipe (worker.py).

An `Assign` hands the worker a run; `None` tells it to exit; a `SetWatched` says that the run is watched in the
live view (or no longer is), at any time, also while the run trains. The worker reads assignments when it is
free, and its `RunWatcher` (watching.py) looks for watch changes between episodes.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any


@dataclass(frozen=True, slots=True)
class Assign:
    """A run for the worker: its spec (learners.running.training.RunSpec as JSON: the worker validates what it is sent
    to train), where to resume, how to batch."""

    run_id: int
    spec_json: str
    checkpoint: dict[str, Any] | None
    batch: int
    last: bool  # the worker exits after this run, whatever its end


@dataclass(frozen=True, slots=True)
class SetWatched:
    """Someone watches the run (or no longer does): record episodes for the live view while watched."""

    run_id: int
    watched: bool


class Inbox:
    """The worker's side of its pipe from the executor: assignments, and watch changes in between."""

    def __init__(self, conn: Connection) -> None:
        self.conn = conn
        self._kept: deque[Assign | None] = deque()
        self.watched: dict[int, bool] = {}

    def next_assignment(self) -> Assign | None:
        """The next run (None: exit); watch changes that arrive between runs are noted on the way."""
        while True:
            message = self._kept.popleft() if self._kept else self.conn.recv()
            if not self._note(message):
                return message

    def poll_watch(self) -> None:
        """Read whatever arrived without waiting; anything but a watch change is kept for next_assignment."""
        while self.conn.poll():
            message = self.conn.recv()
            if not self._note(message):
                self._kept.append(message)

    def _note(self, message: Assign | SetWatched | None) -> bool:
        if isinstance(message, SetWatched):
            self.watched[message.run_id] = message.watched
            return True
        return False
