"""What a run reports as it trains: the events of learners.training.execute, one typed shape each.

In order: curve points in batches (`CurvePoints`, with what drove each episode), the greedy evaluations
(`EvaluationPoint` itself), checkpoints (`Checkpoint`, after the points they cover) and at the end `Done`, with
the converged network. `evonav train` collects them in its worker processes; the service's workers send them
to the server (server/executor/events.py adds what only an executor can say: started, stopped, failed, exited,
and the live view's frames).

Plain frozen dataclasses, so they pickle cheaply across pipes and Ray, and a consumer matches on their class.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from operator import attrgetter
from typing import Any

import numpy as np

from learners.mlp import MLPArchitecture
from learners.training import EpisodePoint, EpisodeReplay, EvaluationPoint


@dataclass(frozen=True, slots=True)
class CurvePoints:
    """Consecutive points of the learning curve, and what drove each episode (the same episodes, in order)."""

    points: tuple[EpisodePoint, ...]
    replays: tuple[EpisodeReplay, ...]

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        # Pickled as plain tuples of field values: a slotted dataclass pickles through Python-level state
        # functions, 3x slower per point (benchmarks/event_encoding.py), and these are most of what workers send.
        return _curve_points, (tuple(map(_POINT, self.points)), tuple(map(_REPLAY, self.replays)))


_POINT = attrgetter(*(f.name for f in fields(EpisodePoint)))
_REPLAY = attrgetter(*(f.name for f in fields(EpisodeReplay)))


def _curve_points(points: tuple[tuple[Any, ...], ...], replays: tuple[tuple[Any, ...], ...]) -> CurvePoints:
    return CurvePoints(tuple(EpisodePoint(*p) for p in points), tuple(EpisodeReplay(*r) for r in replays))


@dataclass(frozen=True, slots=True)
class Checkpoint:
    """The learner's whole state after `episode` episodes: a run resumed from it continues exactly."""

    episode: int
    state: dict[str, Any]


@dataclass(frozen=True, slots=True)
class ConvergedNetwork:
    """The best policy's network at the end of a run: its architecture and flat parameters (learners.mlp)."""

    architecture: dict[str, Any]  # MLPArchitecture's fields
    params: list[float]

    @classmethod
    def of(cls, architecture: MLPArchitecture, params: np.ndarray) -> ConvergedNetwork:
        return cls(asdict(architecture), params.tolist())


@dataclass(frozen=True, slots=True)
class Done:
    """The run trained all its `episodes`; `network` is None for learners without one."""

    episodes: int
    network: ConvergedNetwork | None


TrainingEvent = CurvePoints | EvaluationPoint | Checkpoint | Done
