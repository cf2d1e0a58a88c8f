"""The executor contract (design notes section 5): what the supervisor drives, whichever backend trains the runs.

Two implementations: local.py (worker processes on this machine, one run at a time each) and ray_backend.py (a
Ray task per run, on this machine or a cluster); choice.py builds the one the settings name. The supervisor is
the only caller, from its one thread, so an executor need not be thread-safe towards it.

- `submit` starts a run from its spec (and checkpoint, when it resumes).
- `cancel` asks a run to stop (it checkpoints and says Stopped); after the grace period it is killed.
- `kill` ends a run now (a deleted experiment): whatever it still sends is dropped by the recorder.
- `watch` tells a run whether someone watches it: only then does it record episodes and send Frames.
- `poll` returns what the runs sent since the last call (events.py), waiting up to `timeout` s for the first
  one or for a `wake` descriptor (the supervisor's doorbell) to be readable. Per run, events come in the order
  sent, and an attempt's `Exited` always comes after everything else of it.
- `shutdown` stops everything (cooperatively, then by force) and returns the last events.
- `running` is the set of runs that have not said their last word; `keep_spares` lets a backend start workers
  ahead of runs (local: a spare process that has already imported the simulator).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

from learners.running.training import RunSpec
from server.executor.events import ExecutorEvent


class Executor(Protocol):
    def submit(self, run_id: int, spec: RunSpec, checkpoint: dict[str, Any] | None) -> int:
        """Start the run; returns the worker's pid when it is known now (0 when it comes with `Started`)."""
        ...

    def cancel(self, run_id: int, grace_s: float | None = None) -> None: ...

    def kill(self, run_id: int) -> None: ...

    def watch(self, run_id: int, watched: bool) -> None: ...

    def poll(self, timeout: float, wake: Sequence[int] = ()) -> list[ExecutorEvent]: ...

    def shutdown(self, grace_s: float) -> list[ExecutorEvent]: ...

    @property
    def running(self) -> set[int]: ...

    def keep_spares(self, n: int) -> None: ...
