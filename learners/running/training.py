"""One run: a learner, a scenario, a seed and N episodes, deterministic from its seed and resumable.

Randomness is split so that resuming is exact and runs compare fairly:
- the learner's own generator (initial networks, epsilon choices, mutations, sampling) is derived from the run
  seed and saved in every checkpoint;
- the generator of episode k (its start position and heading, its noise draws) is derived from the run seed
  and k alone, so it does not depend on what happened before: every learner with the same run seed meets the
  same sequence of starts (common random numbers), and a resumed run meets the same starts it would have.

Besides the per-episode objective (the paper's curves), every `eval_every` episodes the learner's best policy
is run greedily from a fixed set of evaluation starts: a curve not blurred by exploration.

Any episode can be driven again exactly: its start and noise come from episode_rng(seed, k), and what the
learner contributed is kept per episode as an `EpisodeReplay` (the network that drove it, and the state of the
learner's generator when the policy draws from it while driving: the random driver, the policy gradient's
softmax). `Run.replay_episode` rebuilds that policy and drives the same episode, step for step.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from learners.algorithms.base import Learner
from learners.algorithms.registry import learner_params, make_learner
from learners.running.events import (
    Checkpoint,
    ConvergedNetwork,
    CurvePoints,
    Done,
    EpisodePoint,
    EpisodeReplay,
    EvaluationPoint,
    TrainingEvent,
)
from learners.running.gate import EpisodeGate
from learners.running.stages import RunStage, first_episodes, stage_index
from sim.episode import EpisodeResult, Simulator
from sim.policy import PathQualityPolicy
from sim.scenario import Scenario

LEARNER_STREAM = 0
EPISODE_STREAM = 1
EVALUATION_STREAM = 2
TRANSFER_STREAM = 3  # the episodes that re-evaluate a population at a stage boundary (learners/running/stages.py)


class RunSpec(BaseModel):
    """Everything that defines a run. Two equal specs give identical runs."""

    model_config = ConfigDict(extra="forbid")

    learner: str
    learner_params: dict[str, Any] = Field(default_factory=dict)
    scenario: Scenario
    episodes: int = Field(ge=1, le=1_000_000)
    seed: int = Field(ge=0, lt=2**63)
    eval_every: int = Field(50, ge=0, le=100_000, description="0: no greedy evaluation")
    eval_starts: int = Field(10, ge=1, le=200)
    checkpoint_every: int = Field(100, ge=1, le=100_000)
    stages: list[RunStage] | None = Field(
        None,
        description="a staged run (learners/running/stages.py): its stages in order; `scenario` is then the first "
        "stage's and `episodes` their sum. None: one stage, `scenario` for all `episodes`",
    )

    @model_validator(mode="after")
    def _stages_agree(self) -> RunSpec:
        if self.stages is not None:
            if not self.stages:
                raise ValueError("stages: a staged run has at least one stage")
            if self.scenario != self.stages[0].scenario:
                raise ValueError("scenario: a staged run's scenario is its first stage's")
            if self.episodes != sum(st.episodes for st in self.stages):
                raise ValueError("episodes: a staged run's episodes are its stages' together")
        return self

    def all_stages(self) -> list[RunStage]:
        """The stages, a one-stage run's included (its one stage)."""
        return self.stages or [RunStage(episodes=self.episodes, scenario=self.scenario)]

    def stage_firsts(self) -> list[int]:
        return first_episodes(self.all_stages())

    def stage_of(self, episode: int) -> int:
        """The index of the stage episode `episode` (numbered across stages, from 0) is trained in."""
        return 0 if self.stages is None else stage_index(self.stage_firsts(), episode)

    def scenario_at(self, episode: int) -> Scenario:
        """The world episode `episode` is trained in."""
        return self.scenario if self.stages is None else self.stages[self.stage_of(episode)].scenario

    def noise_level_at(self, episode: int) -> float:
        """Episode `episode`'s noise level: its stage's schedule, counted from the stage's first episode."""
        if self.stages is None:
            return self.scenario.noise.level_at(episode)
        i = self.stage_of(episode)
        return self.stages[i].scenario.noise.level_at(episode - self.stage_firsts()[i])

    def final_scenario(self) -> Scenario:
        """The world the run ends in: where its converged network was trained last."""
        return self.all_stages()[-1].scenario


class EpisodeWatcher(Protocol):
    """Someone watching a run (the live view): asked between episodes whether to record the next one."""

    def wants_episode(self) -> bool: ...

    def episode(self, point: EpisodePoint, result: EpisodeResult) -> None:
        """A recorded episode: `result.trajectory` holds it step by step."""


def episode_rng(seed: int, episode: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(EPISODE_STREAM, episode)))


def evaluation_rng(seed: int, start: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(EVALUATION_STREAM, start)))


def transfer_rng(seed: int, stage: int, network: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(TRANSFER_STREAM, stage, network)))


def learner_rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(LEARNER_STREAM,)))


class Run:
    """A run that can be stepped episode by episode, checkpointed and resumed."""

    def __init__(self, spec: RunSpec, checkpoint: dict[str, Any] | None = None) -> None:
        self.spec = spec
        params = learner_params(spec.learner, spec.learner_params)
        self.learner: Learner = make_learner(spec.learner, params, learner_rng(spec.seed))
        self._sims: dict[int, Simulator] = {}
        self.episode = 0
        self.last_replay: EpisodeReplay | None = None
        self.last_result: EpisodeResult | None = None
        if checkpoint is not None:
            self.learner.load_state_dict(checkpoint["learner"])
            self.episode = int(checkpoint["episode"])
        # The stage whose world the learner's state belongs to: that of the last episode it learned from. A
        # checkpoint is only ever taken between episodes, before the next stage is entered, so a run resumed
        # at a stage's first episode enters that stage (re-evaluates, resets) exactly as an unbroken run does.
        self.entered = spec.stage_of(max(0, self.episode - 1))

    def sim_for(self, episode: int) -> Simulator:
        """The simulator of episode `episode`'s stage (one per stage, made when first needed)."""
        i = self.spec.stage_of(episode)
        if i not in self._sims:
            self._sims[i] = Simulator(self.spec.all_stages()[i].scenario)
        return self._sims[i]

    @property
    def sim(self) -> Simulator:
        """The simulator of the stage the run is in (of its next episode; the last stage once done)."""
        return self.sim_for(min(self.episode, self.spec.episodes - 1))

    def _transfer_driver(self, sim: Simulator, stage: int, spec: RunStage) -> Callable[..., EpisodeResult]:
        """Drives the episodes a learner asks for as it enters `stage` (a population's re-evaluation)."""
        level = spec.scenario.noise.level_at(0)

        def drive(policy: PathQualityPolicy, network: int) -> EpisodeResult:
            return sim.run_episode(policy, transfer_rng(self.spec.seed, stage, network), noise_level=level)

        return drive

    def _enter_stages_up_to(self, episode: int) -> None:
        target = self.spec.stage_of(episode)
        while self.entered < target:
            self.entered += 1
            stage = self.spec.all_stages()[self.entered]
            sim = self.sim_for(self.spec.stage_firsts()[self.entered])
            self.learner.enter_world(stage.fitness, self._transfer_driver(sim, self.entered, stage))

    @property
    def done(self) -> bool:
        return self.episode >= self.spec.episodes

    def step(self, *, record: bool = False) -> EpisodePoint:
        """Drive and learn from one episode (`record`: keep its trajectory in `last_result`)."""
        k = self.episode
        self._enter_stages_up_to(k)
        level = self.spec.noise_level_at(k)
        policy = self.learner.policy_for_episode()
        rng_before = self.learner.rng.bit_generator.state
        result = self.sim_for(k).run_episode(policy, episode_rng(self.spec.seed, k), noise_level=level, record=record)
        # Kept before learning: learn() may change the network in place.
        network = self.learner.episode_network()
        drew = self.learner.rng.bit_generator.state != rng_before
        self.last_replay = EpisodeReplay(k, None if network is None else network.tolist(), rng_before if drew else None)
        self.last_result = result
        self.learner.learn(result)
        self.episode = k + 1
        return EpisodePoint.of(k, result)

    def replay_episode(self, replay: EpisodeReplay, *, record: bool = True) -> EpisodeResult:
        """Drive episode `replay.episode` again exactly as it was trained: same policy, start and noise.

        Uses a learner of its own state (call it on a fresh Run of the same spec, not one that trains on).
        """
        if replay.rng is not None:
            self.learner.rng.bit_generator.state = replay.rng
        network = None if replay.network is None else np.asarray(replay.network, dtype=np.float64)
        return self.replay(replay.episode, self.learner.policy_for_replay(network), record=record)

    def replay(self, episode: int, policy: PathQualityPolicy, *, record: bool = True) -> EpisodeResult:
        """Drive episode `episode` again (same start, same noise, same world: its stage's) with `policy`."""
        level = self.spec.noise_level_at(episode)
        sim = self.sim_for(episode)
        return sim.run_episode(policy, episode_rng(self.spec.seed, episode), noise_level=level, record=record)

    def evaluate(self) -> EvaluationPoint:
        """The best policy, greedily, from the run's fixed evaluation starts (at the current noise level, in the
        world of the last episode trained)."""
        # A policy that draws from the learner's generator (the random driver) must not change the run:
        # evaluating or not gives the same training episodes.
        saved = self.learner.rng.bit_generator.state
        policy = self.learner.best_policy()
        last = max(0, self.episode - 1)
        level = self.spec.noise_level_at(last)
        sim = self.sim_for(last)
        results = [
            sim.run_episode(policy, evaluation_rng(self.spec.seed, j), noise_level=level)
            for j in range(self.spec.eval_starts)
        ]
        self.learner.rng.bit_generator.state = saved
        objectives = np.array([r.objective for r in results])
        reached = np.mean([r.reached for r in results])
        return EvaluationPoint(self.episode, float(objectives.mean()), float(objectives.std()), float(reached))

    def checkpoint(self) -> dict[str, Any]:
        return {"episode": self.episode, "learner": self.learner.state_dict()}


def execute(
    spec: RunSpec,
    emit: Callable[[TrainingEvent], None],
    *,
    checkpoint: dict[str, Any] | None = None,
    should_stop: Callable[[], bool] = lambda: False,
    batch: int = 25,
    watcher: EpisodeWatcher | None = None,
) -> bool:
    """Run `spec` to the end (or until `should_stop`), reporting through `emit`. True when it finished.

    Events (learners/running/events.py), in order: curve points in batches of `batch` (`CurvePoints`, each point with
    the `EpisodeReplay` of its episode), `EvaluationPoint`s, a `Checkpoint` every `checkpoint_every` episodes
    after the curve points it covers (also when asked to stop, so a graceful stop or a server restart
    recomputes nothing), and at the end `Done` with the converged network (None for learners without one).
    A consumer that keeps the last checkpoint and the points up to it can always resume without loss or
    duplication: points are keyed by episode.

    A `watcher` is asked before each episode whether it wants it recorded, and is handed the recorded ones
    (recording changes nothing about the episode; it only keeps what happened).

    With the test harness's gate set (learners/running/gate.py), a run is paced, and held before the episodes it names
    after reporting every episode before them (an `emit` with a `flush` method is flushed).
    """
    gate = EpisodeGate.from_environment()
    run = Run(spec, checkpoint)
    points: list[EpisodePoint] = []
    checkpointed = run.episode
    replays: list[EpisodeReplay] = []

    def flush() -> None:
        if points:
            emit(CurvePoints(tuple(points), tuple(replays)))
            points.clear()
            replays.clear()

    def report() -> None:
        flush()
        getattr(emit, "flush", lambda: None)()  # an emit that keeps events back (the worker's Outbox) sends them

    while not run.done:
        if gate is not None:
            gate.before_episode(run.episode, should_stop, report)
        if should_stop():
            flush()
            if run.episode > checkpointed:
                emit(Checkpoint(run.episode, run.checkpoint()))
            return False
        record = watcher is not None and watcher.wants_episode()
        point = run.step(record=record)
        points.append(point)
        replays.append(run.last_replay)
        if record:
            watcher.episode(point, run.last_result)
        k = run.episode
        if len(points) >= batch:
            flush()
        if spec.eval_every and (k % spec.eval_every == 0 or k == spec.episodes):
            flush()
            emit(run.evaluate())
        if k % spec.checkpoint_every == 0 and k < spec.episodes:
            flush()
            emit(Checkpoint(k, run.checkpoint()))
            checkpointed = k
    flush()
    best = run.learner.best_network()
    emit(Done(run.episode, None if best is None else ConvergedNetwork.of(*best)))
    return True
