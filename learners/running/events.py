"""What a run reports as it trains: the events of learners.running.training.execute, one typed shape each.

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

from learners.algorithms.mlp import MLPArchitecture
from sim.episode import EpisodeResult
from sim.spl import spl


@dataclass(frozen=True, slots=True)
class EpisodePoint:
    """One point of a learning curve."""

    episode: int
    objective: float
    reached: bool
    time_s: float
    path_length_m: float
    collision_time_s: float
    noise_level: float
    # Success weighted by path length, the straight line as the shortest path (sim/spl.py); NaN: not known.
    spl: float = float("nan")

    @classmethod
    def of(cls, episode: int, r: EpisodeResult) -> EpisodePoint:
        return cls(
            episode, r.objective, r.reached, r.time_s, r.path_length_m, r.collision_time_s, r.noise_level,
            spl(r.reached, r.terms.d_best, r.path_length_m),
        )  # fmt: skip


@dataclass(frozen=True, slots=True)
class EvaluationPoint:
    """The best policy so far, run greedily from the fixed evaluation starts after `episode` episodes."""

    episode: int
    objective_mean: float
    objective_std: float
    reached_fraction: float


@dataclass(frozen=True, slots=True)
class EpisodeReplay:
    """What drove episode `episode` beyond the run's spec and seed: with them, enough to drive it again exactly.

    `network`: the flat parameters of the network that drove it (learners with a network; 41 numbers for the
    paper's 2-10-1). `rng`: the learner's generator state when the episode started, kept only when the policy
    drew from it while driving (None: the policy is deterministic given its network).
    """

    episode: int
    network: list[float] | None
    rng: dict[str, Any] | None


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
    """The best policy's network at the end of a run: its architecture and flat parameters (learners.algorithms.mlp)."""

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
