"""The interface every learner shares, so that all curves come out of one training loop.

A learner is asked for the policy that drives the next episode, told that episode's result, and can say which
policy is its best so far. Its complete state, random generator included, can be saved and restored: a run
resumed from a checkpoint continues exactly as if it had never stopped.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict

from learners.algorithms.mlp import MLPArchitecture
from sim.episode import EpisodeResult
from sim.policy import PathQualityPolicy


class LearnerParams(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Learner(ABC):
    kind: ClassVar[str]
    summary: ClassVar[str]
    Params: ClassVar[type[LearnerParams]]
    uses_network: ClassVar[bool] = False

    def __init__(self, params: LearnerParams, rng: np.random.Generator) -> None:
        self.params = params
        self.rng = rng

    @abstractmethod
    def policy_for_episode(self) -> PathQualityPolicy:
        """The policy that drives the next episode (a mutant, a stochastic policy, the fixed navigator)."""

    def learn(self, result: EpisodeResult) -> None:  # noqa: B027 - learning is optional (the baselines)
        """Take the result of the episode driven by the last `policy_for_episode`."""

    @abstractmethod
    def best_policy(self) -> PathQualityPolicy:
        """The best policy so far, to be run greedily (evaluation, the converged network)."""

    def best_network(self) -> tuple[MLPArchitecture, np.ndarray] | None:
        """The best policy's network (architecture, flat parameters), for learners that use one."""
        return None

    def episode_network(self) -> np.ndarray | None:
        """The flat parameters that drove the last episode (kept so any episode can be replayed)."""
        return None

    @abstractmethod
    def policy_for_replay(self, network: np.ndarray | None) -> PathQualityPolicy:
        """The policy that drove an episode, from that episode's `episode_network()`; a policy that draws
        while driving draws from `self.rng` (set to the episode's starting state by the caller). Every learner
        says how, because any point of its curve can be replayed."""

    def enter_world(  # noqa: B027 - most learners carry everything across a stage boundary as it is
        self, fitness: str, drive: Callable[[PathQualityPolicy, int], EpisodeResult]
    ) -> None:
        """A staged run enters its next stage's world (learners/running/stages.py): `fitness` says what becomes of
        fitness measured in the old world; `drive(policy, i)` drives one episode in the new world (the i-th
        such episode of this boundary, with a start of its own), for a learner that re-measures there."""

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly: JSON-serialisable (floats round-trip exactly)."""
        return {"rng": self.rng.bit_generator.state}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.rng.bit_generator.state = state["rng"]
