"""Everything an executor reports about a run: one typed union, the same from local workers and Ray tasks.

A run's events, in the order its attempt sends them:

    Started            the worker (a process here, a Ray worker there) took the run
    CurvePoints, EvaluationPoint, Checkpoint      what training reports (learners/running/events.py); the workers send
                                                 curve points as arrays, `CurveArrays`
                                                 (learners/running/curve_arrays.py)
    Done | Stopped | Failed                       its last word: the run ended, was asked to stop, or raised
    Exited             the attempt is over (after every event it sent); `finished` is False when it ended
                       without a last word (kill -9, out of memory, a lost node): the supervisor resumes the run
                       from its checkpoint

and, only while someone watches the run, `Frame`s: recorded episodes for the live view, never stored.

An executor (protocol.py) delivers them as (run id, event) pairs, in order per run. The supervisor writes them
(the recorder) and hands the frames on. Where a later rule plugs in: a run's `Done` says how many episodes it
trained, which is what a check that every episode was stored before an experiment is called done compares
against; and `poll` is the only way events leave an executor, which is where back-pressure belongs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from learners.running.curve_arrays import CurveArrays
from learners.running.events import Checkpoint, ConvergedNetwork, CurvePoints, Done, EpisodePoint, EvaluationPoint
from sim.episode import EpisodeResult
from sim.trajectory import Trajectory

__all__ = [
    "Checkpoint",
    "ConvergedNetwork",
    "CurveArrays",
    "CurvePoints",
    "Done",
    "EvaluationPoint",
    "ExecutorEvent",
    "Exited",
    "Failed",
    "Frame",
    "RunEvent",
    "Started",
    "Stopped",
    "ends_attempt",
    "ends_run",
]


@dataclass(frozen=True, slots=True)
class Started:
    """A worker took the run: its process id (and, on Ray, its node's address)."""

    pid: int
    node: str | None = None


@dataclass(frozen=True, slots=True)
class Stopped:
    """The run stopped because it was asked to (a cancel, or the server shutting down), after its checkpoint."""


@dataclass(frozen=True, slots=True)
class Failed:
    """Training raised: the traceback, for the run's error."""

    error: str


@dataclass(frozen=True, slots=True)
class Exited:
    """The attempt is over. `finished`: it said its last word first (Done, Stopped or Failed); `exitcode` is the
    process's when there is one (None: a warm worker kept for the next run, or a Ray task); `reason` in words."""

    finished: bool
    reason: str
    exitcode: int | None = None


@dataclass(frozen=True, slots=True)
class Frame:
    """A recorded episode of a watched run, for the live view: its curve point, result and trajectory."""

    run_id: int
    point: EpisodePoint
    summary: dict[str, Any]
    trajectory: Trajectory

    @property
    def episode(self) -> int:
        return self.point.episode

    @classmethod
    def of(cls, run_id: int, point: EpisodePoint, result: EpisodeResult) -> Frame:
        assert result.trajectory is not None, "a frame is a recorded episode"
        return cls(run_id, point, result.summary(), result.trajectory)


RunEvent = Started | CurveArrays | CurvePoints | EvaluationPoint | Checkpoint | Done | Stopped | Failed | Exited | Frame
ExecutorEvent = tuple[int, RunEvent]  # (run id, event)

_LAST_WORDS = (Done, Stopped, Failed)


def ends_run(event: RunEvent) -> bool:
    """The run's last word (Done, Stopped, Failed): its worker's slot is free from here on."""
    return isinstance(event, _LAST_WORDS)


def ends_attempt(event: RunEvent) -> bool:
    """A last word or the attempt's end: what the supervisor writes at once rather than with the next batch."""
    return isinstance(event, (*_LAST_WORDS, Exited))
