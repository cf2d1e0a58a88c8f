"""A worker's side of the pipe for training's events: several at a time, and the server's liveness now and then.

`execute` reports a `CurvePoints` every 25 episodes, an evaluation every 50 and a checkpoint every 100: for the
rule-based navigator on `dense` (about 1 800 episodes a second) that is over 120 messages a second per worker,
each pickled, written, woken up for, polled and unpickled on both sides. The server writes progress at most every
half second anyway (the supervisor coalesces it), so `Outbox` holds events and sends them as one list: at each
checkpoint, at a run's end, and with the first event that comes `SEND_EVERY_S` or more after the last send. (It
sees time pass only when an event comes: a slow learner, whose events are further apart than that, sends each
at once; a fast one holds them for at most about `SEND_EVERY_S`.) The curve points in a list travel as arrays
(`as_arrays`). Holding costs no guarantee: a checkpoint always travels with (or after) the points it covers,
so a worker killed with events still held loses only episodes after its last sent checkpoint, which the resumed
run trains again (and the recorder drops what an earlier attempt stored past that checkpoint, so nothing is
stored twice).

`StopCheck` is `execute`'s `should_stop`, asked before every episode: the stop flag each time (a shared
semaphore, half a microsecond), but whether the server is still alive (a poll of the parent sentinel, several
microseconds, measured at 3% of a fast learner's episode) only every `ALIVE_EVERY_S`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from multiprocessing.process import BaseProcess
from multiprocessing.synchronize import Event
from typing import Any

from learners.running.curve_arrays import CurveArrays
from learners.running.events import Checkpoint, CurvePoints, Done

SEND_EVERY_S = 0.2  # well under the supervisor's 0.5 s, so progress still shows about every half second
ALIVE_EVERY_S = 0.2


class Outbox:
    """`execute`'s `emit`: holds events and sends them as one list (`send` is the pipe's)."""

    def __init__(self, send: Callable[[Any], None], every_s: float = SEND_EVERY_S) -> None:
        self._send = send
        self.every_s = every_s
        self._held: list[Any] = []
        self._sent_at = -float("inf")  # a run's first event goes at once: its progress shows from the start

    def __call__(self, event: Any) -> None:
        self._held.append(event)
        if isinstance(event, (Checkpoint, Done)) or time.monotonic() - self._sent_at >= self.every_s:
            self.flush()

    def flush(self) -> None:
        """Send what is held (also before a worker's own last word, Stopped or Failed)."""
        if self._held:
            held, self._held = self._held, []
            self._send(as_arrays(held))
            self._sent_at = time.monotonic()


def as_arrays(events: list[Any]) -> list[Any]:
    """`events` with each run of consecutive `CurvePoints` as one `CurveArrays`, in the same order.

    The server stores curve points and replays as arrays; sent as objects, rebuilding an object per episode when
    they were unpickled was a tenth of the server's CPU (learners/running/curve_arrays.py).
    """
    out: list[Any] = []
    curve: list[CurvePoints] = []
    for event in events:
        if isinstance(event, CurvePoints):
            curve.append(event)
            continue
        if curve:
            out.append(CurveArrays.of(curve))
            curve = []
        out.append(event)
    if curve:
        out.append(CurveArrays.of(curve))
    return out


class StopCheck:
    """`execute`'s `should_stop`: the stop flag, or the server gone (looked at every `every_s` seconds)."""

    def __init__(self, stop: Event, server: BaseProcess | None, every_s: float = ALIVE_EVERY_S) -> None:
        self._stop = stop
        self._server = server
        self.every_s = every_s
        self._next = 0.0

    def __call__(self) -> bool:
        if self._stop.is_set():
            return True
        if self._server is None:
            return False
        now = time.monotonic()
        if now < self._next:
            return False
        self._next = now + self.every_s
        return not self._server.is_alive()
