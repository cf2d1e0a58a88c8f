"""Frames of watched runs: who watches which run, and the latest recorded episode of each (latest wins).

The supervisor hands every `frame` event here (`offer`, never blocks: it replaces the run's slot), and the
viewers' players take the newest one when they are ready for an episode (`newer`). A run is watched while at
least one viewer watches it: the first viewer turns its worker's recording on (`set_watched(run, True)`), the
last one to leave turns it off and drops the run's slot, so a closed browser leaves nothing behind.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

from server.executor.events import Frame


@dataclass(frozen=True)
class Latest:
    """A run's newest frame, numbered: `serial` increases with every frame offered, across runs."""

    serial: int
    frame: Frame


class FrameHub:
    def __init__(self, set_watched: Callable[[int, bool], None] = lambda run_id, watched: None) -> None:
        self._set_watched = set_watched
        self._lock = threading.Condition()
        self._watchers: dict[int, int] = {}
        self._latest: dict[int, Latest] = {}
        self._untaken: set[int] = set()  # runs whose latest frame no viewer has taken yet
        self._serial = 0
        self.offered = 0
        self.dropped = 0  # frames replaced before any viewer took them

    def connect(self, set_watched: Callable[[int, bool], None]) -> None:
        """Route watch changes to the executor (the supervisor), telling it what is watched already."""
        with self._lock:
            self._set_watched = set_watched
            watched = list(self._watchers)
        for run_id in watched:
            set_watched(run_id, True)

    def watch(self, run_id: int) -> None:
        with self._lock:
            first = run_id not in self._watchers
            self._watchers[run_id] = self._watchers.get(run_id, 0) + 1
        if first:
            self._set_watched(run_id, True)

    def unwatch(self, run_id: int) -> None:
        with self._lock:
            n = self._watchers.get(run_id, 0) - 1
            if n > 0:
                self._watchers[run_id] = n
                return
            self._watchers.pop(run_id, None)
            self._latest.pop(run_id, None)
            self._untaken.discard(run_id)
        self._set_watched(run_id, False)

    @property
    def watched(self) -> set[int]:
        with self._lock:
            return set(self._watchers)

    def offer(self, run_id: int, frame: Frame) -> None:
        """A watched run's recorded episode; one nobody watches any more is dropped."""
        with self._lock:
            self.offered += 1
            if run_id not in self._watchers:
                self.dropped += 1
                return
            self._serial += 1
            if run_id in self._untaken:
                self.dropped += 1
            self._latest[run_id] = Latest(self._serial, frame)
            self._untaken.add(run_id)
            self._lock.notify_all()

    def newer(self, run_id: int, serial: int, timeout: float) -> Latest | None:
        """The run's latest frame if it is newer than `serial`, waiting up to `timeout` s for one."""
        with self._lock:
            self._lock.wait_for(lambda: self._has_newer(run_id, serial), timeout)
            frame = self._latest.get(run_id)
            if frame is None or frame.serial <= serial:
                return None
            self._untaken.discard(run_id)
            return frame

    def _has_newer(self, run_id: int, serial: int) -> bool:
        frame = self._latest.get(run_id)
        return frame is not None and frame.serial > serial

    def wake(self) -> None:
        with self._lock:
            self._lock.notify_all()
