"""What runs inside Ray: the relay actor that carries events and flags, and the task that trains one run.

This module imports no Ray at import time (the relay becomes an actor and `train` a task in ray_backend.py), so
it is importable, and its functions testable, without the `ray` extra.

Events go from a task to the relay (fire and forget, numbered: an async actor may run two calls from one caller
out of order, so the executor puts them back in order) and from the relay to the executor, which long-polls it.
Flags go the other way: the executor sets a run's `stop` (cancel) and `watched` (live view) flags on the relay,
and the task reads them without ever waiting for the answer. Each attempt at a run has a token of its own, so
whatever a killed attempt still had in flight can never be taken for its successor's.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import time
import traceback
from typing import Any

from server.executor.events import Failed, Frame, RunEvent, Started, Stopped
from server.executor.watching import Pacer

FLAG_POLL_S = 0.2  # how often a task asks for its flags: a cancel takes effect within this (plus one episode)
PRUNE_EVERY = 64  # sends between forgetting the acknowledgements already received


class Relay:
    """An async actor: one per executor, never training, holding events until the executor drains them."""

    def __init__(self) -> None:
        self._events: list[tuple[int, int, list[RunEvent]]] = []  # (token, seq, events)
        self._frames: dict[int, tuple[int, Frame]] = {}  # token -> (seq, frame): the latest only
        self._flags: dict[int, dict[str, bool]] = {}
        self._arrived = asyncio.Event()

    async def push(self, token: int, seq: int, events: list[RunEvent]) -> None:
        # Frames are never stored and the live view wants the newest: keep one per run, replace it.
        frames = [e for e in events if isinstance(e, Frame)]
        if frames:
            self._frames[token] = (seq, frames[-1])
            events = [e for e in events if not isinstance(e, Frame)]
        self._events.append((token, seq, events))
        self._arrived.set()

    async def drain(self, wait_s: float) -> tuple[list[tuple[int, int, list[RunEvent]]], dict[int, Any]]:
        """Everything pushed since the last drain (waiting up to `wait_s` for something), and the latest frames."""
        if not self._events and not self._frames and wait_s > 0:
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._arrived.wait(), wait_s)
        self._arrived.clear()
        events, self._events = self._events, []
        frames, self._frames = self._frames, {}
        return events, frames

    async def set_flag(self, token: int, name: str, value: bool) -> None:
        self._flags.setdefault(token, {"stop": False, "watched": False})[name] = value

    async def flags(self, token: int) -> dict[str, bool]:
        return self._flags.get(token, {"stop": False, "watched": False})

    async def forget(self, token: int) -> None:
        self._flags.pop(token, None)
        self._frames.pop(token, None)


class _Link:
    """The task's side of the relay: numbered sends, and flags read in the background."""

    def __init__(self, ray: Any, relay: Any, token: int) -> None:
        self.ray, self.relay, self.token = ray, relay, token
        self._seq = 0
        self._unacknowledged: list[Any] = []
        self._flags_ref: Any = None
        self._next_flags = 0.0
        self.flags = {"stop": False, "watched": False}

    def send(self, events: list[RunEvent]) -> None:
        self._unacknowledged.append(self.relay.push.remote(self.token, self._seq, events))
        self._seq += 1
        if len(self._unacknowledged) >= PRUNE_EVERY:
            _, self._unacknowledged = self.ray.wait(
                self._unacknowledged, num_returns=len(self._unacknowledged), timeout=0
            )

    def flush(self) -> None:
        """Wait until the relay holds every event sent: then the executor, seeing the task end, has them all."""
        self.ray.get(self._unacknowledged)
        self._unacknowledged = []

    def flag(self, name: str) -> bool:
        now = time.monotonic()
        if now >= self._next_flags:
            if self._flags_ref is not None:
                ready, _ = self.ray.wait([self._flags_ref], timeout=0)
                if ready:
                    self.flags = self.ray.get(self._flags_ref)
                    self._flags_ref = None
            if self._flags_ref is None:
                self._flags_ref = self.relay.flags.remote(self.token)
            self._next_flags = now + FLAG_POLL_S
        return self.flags[name]


class _Watcher:
    """learners.running.training.EpisodeWatcher for a Ray task: while the run is watched (its relay flag), one episode
    at most every FRAME_EVERY_S is recorded and sent as a frame; the relay keeps only the newest, so training never
    waits for a viewer."""

    def __init__(self, link: _Link, run_id: int) -> None:
        self.link, self.run_id, self.pacer = link, run_id, Pacer()

    def wants_episode(self) -> bool:
        return self.pacer.due(self.link.flag("watched"))

    def episode(self, point: Any, result: Any) -> None:
        self.pacer.recorded()
        with contextlib.suppress(Exception):  # a frame is a courtesy: it must never fail the run
            self.link.send([Frame.of(self.run_id, point, result)])


_niced = False


def train(
    relay: Any, token: int, run_id: int, spec_json: str, checkpoint: dict[str, Any] | None, batch: int, nice: int
) -> bool:
    """Train one run (a Ray task), sending what learners.running.training.execute reports; True when it finished.

    The events are those of the local worker (server/executor/worker.py): `Started` (with the pid of the Ray
    worker process and its node), execute's own, frames while the run is watched, then `Stopped` or `Failed`
    when it did not finish.
    """
    import ray

    global _niced
    if not _niced:
        # Ray reuses its worker processes, and niceness only ever goes up: once per process.
        os.nice(nice)
        _niced = True
    link = _Link(ray, relay, token)
    finished = False
    try:
        from learners.running.training import RunSpec, execute
        from server.executor.outbox import as_arrays

        spec = RunSpec.model_validate_json(spec_json)
        link.send([Started(os.getpid(), ray.util.get_node_ip_address())])
        finished = execute(
            spec,
            lambda e: link.send(as_arrays([e])),  # curve points as arrays, as the local workers send them
            checkpoint=checkpoint,
            should_stop=lambda: link.flag("stop"),
            batch=batch,
            watcher=_Watcher(link, run_id),
        )
        if not finished:
            link.send([Stopped()])
    except Exception:
        link.send([Failed(traceback.format_exc())])
    link.flush()
    return finished
