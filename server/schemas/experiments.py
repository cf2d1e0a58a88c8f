"""Experiments and runs, as clients send and see them."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from learners.algorithms.registry import LEARNERS
from learners.analysis.finals import FINAL_PERFORMANCE
from learners.running.stages import DEFAULT_FITNESS_ON_TRANSFER, FitnessOnTransfer
from server.limits import AtMost
from server.status import Status
from sim.presets import PRESETS

PresetName = Literal[tuple(PRESETS)]  # type: ignore[valid-type]
LearnerKind = Literal[tuple(LEARNERS)]  # type: ignore[valid-type]
LABEL_PATTERN = r"^[a-z0-9][a-z0-9._-]{0,39}$"
MAX_STAGES = 10


class ScenarioChoice(BaseModel):
    """A preset, its parameters, and any changes to its scenario.

    Every key besides `preset` and `parameters` changes the preset's scenario, merged field by field: e.g.
    `{"preset": "dense", "platform": "pioneer-3dx", "noise": {"level": 0.1}}`. GET /api/presets shows each
    preset's full scenario, GET /api/scenario-schema every field that may be changed.
    """

    model_config = ConfigDict(
        extra="allow",
        strict=True,
        json_schema_extra={
            "examples": [{"preset": "density", "parameters": {"obstacles": 10}, "noise": {"level": 0.05}}]
        },
    )

    preset: PresetName = Field(description="one of GET /api/presets")
    parameters: dict[str, Any] = Field(
        default_factory=dict,
        description="the preset's own parameters (GET /api/presets: parameter_schema), e.g. {'obstacles': 10} for "
        "density",
    )


class LearnerChoice(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)

    kind: LearnerKind = Field(description="one of GET /api/learners")
    label: str | None = Field(
        None,
        pattern=LABEL_PATTERN,
        description="a name for this learner in this experiment (default: its kind); labels must be unique, so one "
        "kind can run with two parameter sets",
    )
    params: dict[str, Any] = Field(default_factory=dict, description="parameters (GET /api/learners); unset: default")


class StartFrom(BaseModel):
    """Stored networks a first stage starts from, instead of networks drawn at random: one network (every run
    starts from it) or an experiment's converged networks (run r starts from that experiment's run r)."""

    model_config = ConfigDict(
        extra="forbid", strict=True, json_schema_extra={"examples": [{"experiment": 12}, {"network": 40}]}
    )

    network: int | None = Field(None, ge=1, le=2**62, description="a network's id (GET /api/networks)")
    experiment: int | None = Field(
        None,
        ge=1,
        le=2**62,
        description="an experiment's id: each learner starts from the converged networks of that experiment's "
        "learner of the same label, run r from its run r",
    )

    @model_validator(mode="after")
    def _one(self) -> StartFrom:
        if (self.network is None) == (self.experiment is None):
            raise ValueError("give exactly one of network (a network id) or experiment (an experiment id)")
        return self


class StageChoice(BaseModel):
    """One stage of a staged experiment: a world (a scenario choice) and how many episodes to train in it."""

    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [{"episodes": 500, "scenario": {"preset": "density", "parameters": {"obstacles": 5}}}]
        },
    )

    episodes: int = Field(ge=1, le=1_000_000, description="episodes of this stage (per run)")
    scenario: ScenarioChoice
    fitness: FitnessOnTransfer = Field(
        DEFAULT_FITNESS_ON_TRANSFER,
        description="neuro-evolution: what the population's fitness, measured in the previous stage's world, "
        "becomes as this stage starts: keep it, reset it (every network counts as unevaluated), or re-evaluate "
        "(every network drives one episode in this stage's world first). Ignored on the first stage",
    )
    start: StartFrom | None = Field(
        None, description="first stage only: start from stored networks (a network, or an experiment's)"
    )


# A staged experiment (and, as a transfer comparison, its body too): 500 episodes among 5 obstacles, then 1500
# among 15.
STAGED_EXAMPLE = {
    "name": "transfer: 5 obstacles, then 15",
    "stages": [
        {"episodes": 500, "scenario": {"preset": "density", "parameters": {"obstacles": 5}}},
        {"episodes": 1500, "scenario": {"preset": "density", "parameters": {"obstacles": 15}}},
    ],
    "learners": [{"kind": "neuroevolution"}],
    "runs": 10,
    "seed": 0,
}


class ExperimentCreate(BaseModel):
    # Strict: `false` is not 0 episodes and "10" is not 10 runs; what the schema says is what is accepted.
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [
                {
                    "name": "dense, NE vs rule-based",
                    "scenario": {"preset": "dense"},
                    "learners": [{"kind": "neuroevolution"}, {"kind": "rule-based"}],
                    "episodes": 2000,
                    "runs": 10,
                    "seed": 0,
                },
                STAGED_EXAMPLE,
            ]
        },
    )

    # No NUL characters: PostgreSQL's text cannot hold them.
    name: str = Field(min_length=1, max_length=200, pattern=r"^[^\x00]*$", description="any text but NUL characters")
    scenario: ScenarioChoice | None = Field(None, description="the world of every episode (or give `stages`)")
    learners: list[LearnerChoice] = Field(min_length=1, max_length=8)
    # This server's limits (server/limits.py): the schema says what is accepted.
    episodes: Annotated[int, Field(ge=1), AtMost("episodes")] | None = Field(
        None, description="episodes per run (with `scenario`)"
    )
    stages: list[StageChoice] | None = Field(
        None,
        min_length=1,
        max_length=MAX_STAGES,
        description="instead of `scenario` and `episodes`: the stages of a staged training, in order; each run "
        "trains `episodes` episodes in each stage's world and its learner carries over from stage to stage "
        "(episodes are numbered across stages: stage 2's first is stage 1's episode count)",
    )
    runs: Annotated[int, AtMost("runs")] = Field(
        ge=1, description="runs per learner; run r of every learner shares one seed"
    )
    seed: int = Field(0, ge=0, lt=2**63, description="the experiment's seed; every run seed derives from it")
    eval_every: int = Field(50, ge=0, le=100_000, description="greedy evaluation every this many episodes (0: off)")
    eval_starts: int = Field(10, ge=1, le=200, description="evaluation starts per greedy evaluation")

    @model_validator(mode="after")
    def _one_form(self) -> ExperimentCreate:
        # The fields' own checks come first; this one only runs on a body whose fields are all valid.
        if self.stages is None and (self.scenario is None or self.episodes is None):
            missing = " and ".join(f for f in ("scenario", "episodes") if getattr(self, f) is None)
            raise ValueError(f"{missing} missing: give scenario and episodes, or stages (a list of stages)")
        if self.stages is not None and (self.scenario is not None or self.episodes is not None):
            given = " and ".join(f for f in ("scenario", "episodes") if getattr(self, f) is not None)
            raise ValueError(
                f"stages and {given} given: a staged experiment's scenario and episodes are its stages'; give "
                "either scenario and episodes, or stages"
            )
        return self

    def stage_list(self) -> list[StageChoice]:
        """The stages; an experiment of one scenario is one stage."""
        if self.stages is not None:
            return self.stages
        assert self.scenario is not None and self.episodes is not None
        return [StageChoice(episodes=self.episodes, scenario=self.scenario)]

    def total_episodes(self) -> int:
        return sum(st.episodes for st in self.stage_list())


class LearnerConfig(BaseModel):
    label: str
    kind: str
    params: dict[str, Any] = Field(description="every parameter, defaults included")


class StageOut(BaseModel):
    index: int
    episodes: int
    first_episode: int = Field(description="the run's episode number of the stage's first episode")
    fitness: str = Field(description="what became of neuro-evolution's fitness as the stage started")
    scenario_request: dict[str, Any] = Field(description="the stage's scenario as posted")
    scenario: dict[str, Any] = Field(description="the stage's full scenario")


class ExperimentConfig(BaseModel):
    scenario_request: dict[str, Any] = Field(
        description="the scenario as posted (a staged experiment: its last stage's)"
    )
    scenario: dict[str, Any] = Field(
        description="the full scenario every run uses (a staged experiment: the last stage's, where it ends up)"
    )
    learners: list[LearnerConfig]
    episodes: int
    runs: int
    seed: int
    eval_every: int
    eval_starts: int
    checkpoint_every: int
    stages: list[StageOut] | None = Field(
        None, description="a staged experiment's stages, with the episode each starts at; none: one scenario"
    )
    start: dict[str, Any] | None = Field(
        None, description="the stored networks its first stage started from, as posted ({network} or {experiment})"
    )


class Progress(BaseModel):
    runs_total: int
    runs_done: int
    runs_running: int
    runs_queued: int
    runs_failed: int
    runs_cancelled: int
    episodes_total: int
    episodes_done: int
    fraction: float = Field(ge=0, le=1, description="episodes done / episodes total")
    rate_episodes_per_s: float | None = Field(description="episodes per second of the running runs together")
    eta_s: float | None = Field(description="seconds to go at the current rate (none while nothing runs)")
    stalled: str | None = Field(
        None,
        description="why its runs stand still, while they do: the database cannot write (disk full, read-only, "
        "locked, unreachable); training is paused and carries on by itself when it can. None otherwise",
    )


class StudyRef(BaseModel):
    """The study an experiment is a point of."""

    id: int
    name: str
    point: int = Field(description="the point's index in the study")
    values: dict[str, Any] = Field(description="the study's axis values at this point")


class ExperimentSummary(BaseModel):
    id: int
    name: str
    status: Status
    preset: str
    learners: list[str] = Field(description="the learners' labels")
    episodes: int
    runs: int
    created_at: datetime
    updated_at: datetime = Field(description="when its status, or the status of one of its runs, last changed")
    finished_at: datetime | None
    progress: Progress
    study: StudyRef | None = Field(None, description="the study this experiment is a point of, if any")


class ExperimentDetail(ExperimentSummary):
    config: ExperimentConfig


class Incident(BaseModel):
    at: datetime
    episode: int | None = Field(description="the episode it happened at (as far as was stored)")
    what: str


class RunOut(BaseModel):
    id: int
    experiment_id: int
    index: int = Field(description="run number within its learner")
    learner: str
    kind: str
    seed: int
    status: Status
    episodes: int
    episodes_done: int
    attempts: int = Field(description="worker processes started for this run")
    deaths: int = Field(description="workers that died without finishing (each resumed from its checkpoint)")
    checkpoint_episode: int | None = Field(description="episode of the latest checkpoint")
    final_performance: float | None = Field(description=f"{FINAL_PERFORMANCE}; none until the run is done")
    network_id: int | None
    error: str | None
    incidents: list[Incident] = Field(
        default_factory=list,
        description="what happened to the run on the way, oldest first: a worker that died, a checkpoint that "
        "could not be used (the run started over), episodes that were not stored (the run went on from before them)",
    )
    worker_pid: int | None = Field(description="the worker process, while running")
    started_at: datetime | None
    finished_at: datetime | None


class TransferCreate(ExperimentCreate):
    """A transfer comparison: the staged experiment, and beside it the same learners, runs and seed trained in
    its last stage's world from scratch. It is stored as a study of two points (0: staged, 1: from scratch),
    whose report is GET /api/studies/{id}/transfer."""

    model_config = ConfigDict(json_schema_extra={"examples": [{**STAGED_EXAMPLE, "name": "more obstacles: 5 -> 15"}]})

    scratch_episodes: int | None = Field(
        None,
        ge=1,
        le=1_000_000,
        description="episodes from scratch in the target world (default: the stages' sum, equal episodes in all); "
        "at least the target stage's, which is what the two are compared at",
    )

    @model_validator(mode="after")
    def _two_stages(self) -> TransferCreate:
        if self.stages is None or len(self.stages) < 2:
            raise ValueError("stages: a transfer needs two or more stages: the source world(s), then the target")
        target = self.stages[-1].episodes
        if self.scratch_episodes is not None and self.scratch_episodes < target:
            raise ValueError(
                f"scratch_episodes: at least the target stage's {target} episodes, so the two compare at equal "
                "episodes in the target world"
            )
        return self
