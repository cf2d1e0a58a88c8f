"""Staged training: a run trained in one world, then carried on in another (a curriculum, a policy transfer).

A staged run is a sequence of stages, each a full scenario and a number of episodes; the run's episodes are
numbered across them (stage 2's first episode is stage 1's episode count). The learner is one object for the
whole run: its networks, its generator and its statistics carry across a boundary, which is what transfer is.
Only one thing is asked at a boundary, because only one thing the learner keeps was measured in the old world
and means something else in the new one: the neuro-evolution population's fitness. `FITNESS_ON_TRANSFER`:

- `keep`: the fitness stays as it was measured in the old world. The population's best stays the old world's
  best until its own mutants' episodes (parent credit) pull its fitness down: stale elitism.
- `reset`: every network counts as not yet evaluated, so the next N mutants (of randomly picked networks, since
  nothing is best yet) replace the population: the old networks are kept as starting material only.
- `re-evaluate` (the default): every network drives one episode in the new world, unmutated and before the
  stage's first training episode, and that episode's objective becomes its fitness. It costs N episodes of
  compute (20 for the paper's population), not counted as training episodes, and keeps both the networks and
  a ranking that is true in the world they now train in.

The policy-gradient learner keeps its weights and its baseline (a running average of objectives that forgets
the old world at its own rate, `baseline_rate`); it has no fitness, so the choice does not apply to it.

The episodes of the re-evaluation have starts of their own (a stream of the run seed, the stage and the
network's index), so they never shift a training episode's start: a staged run's episode k meets the start
episode k of any run with the same seed meets.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from sim.scenario import Scenario

FitnessOnTransfer = Literal["keep", "reset", "re-evaluate"]
FITNESS_ON_TRANSFER: tuple[str, ...] = ("keep", "reset", "re-evaluate")
DEFAULT_FITNESS_ON_TRANSFER: FitnessOnTransfer = "re-evaluate"


class RunStage(BaseModel):
    """One stage of a run: a world and how many episodes to train in it."""

    model_config = ConfigDict(extra="forbid")

    episodes: int = Field(ge=1, le=1_000_000)
    scenario: Scenario
    fitness: FitnessOnTransfer = Field(
        DEFAULT_FITNESS_ON_TRANSFER,
        description="what the population's fitness, measured in the previous stage's world, becomes as this "
        "stage starts: keep, reset, or re-evaluate (every network drives one episode in this world); "
        "neuro-evolution only, and ignored on the first stage",
    )


def first_episodes(stages: list[RunStage]) -> list[int]:
    """The run's episode number of each stage's first episode."""
    out, k = [], 0
    for stage in stages:
        out.append(k)
        k += stage.episodes
    return out


def stage_index(firsts: list[int], episode: int) -> int:
    """The stage episode `episode` (0-based, numbered across stages) belongs to."""
    i = 0
    while i + 1 < len(firsts) and episode >= firsts[i + 1]:
        i += 1
    return i
