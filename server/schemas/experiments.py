"""Experiments and runs, as clients send and see them."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, create_model

from learners.metrics import FINAL_PERFORMANCE
from learners.registry import LEARNERS
from server.status import Status
from sim.presets import PRESETS

PresetName = Literal[tuple(PRESETS)]  # type: ignore[valid-type]
LearnerKind = Literal[tuple(LEARNERS)]  # type: ignore[valid-type]
LABEL_PATTERN = r"^[a-z0-9][a-z0-9._-]{0,39}$"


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
                }
            ]
        },
    )

    # No NUL characters: PostgreSQL's text cannot hold them.
    name: str = Field(min_length=1, max_length=200, pattern=r"^[^\x00]*$", description="any text but NUL characters")
    scenario: ScenarioChoice
    learners: list[LearnerChoice] = Field(min_length=1, max_length=8)
    episodes: int = Field(ge=1, le=1_000_000, description="episodes per run (the server may allow fewer)")
    runs: int = Field(ge=1, le=10_000, description="runs per learner; run r of every learner shares one seed")
    seed: int = Field(0, ge=0, lt=2**63, description="the experiment's seed; every run seed derives from it")
    eval_every: int = Field(50, ge=0, le=100_000, description="greedy evaluation every this many episodes (0: off)")
    eval_starts: int = Field(10, ge=1, le=200, description="evaluation starts per greedy evaluation")


def limited(max_episodes: int, max_runs: int) -> type[ExperimentCreate]:
    """ExperimentCreate with this server's limits in its schema, so the OpenAPI document says what is allowed."""
    return create_model(
        "ExperimentCreate",
        __base__=ExperimentCreate,
        episodes=(int, Field(ge=1, le=max_episodes, description="episodes per run")),
        runs=(int, Field(ge=1, le=max_runs, description="runs per learner; run r of every learner shares one seed")),
    )


class LearnerConfig(BaseModel):
    label: str
    kind: str
    params: dict[str, Any] = Field(description="every parameter, defaults included")


class ExperimentConfig(BaseModel):
    scenario_request: dict[str, Any] = Field(description="the scenario as posted")
    scenario: dict[str, Any] = Field(description="the full scenario every run uses")
    learners: list[LearnerConfig]
    episodes: int
    runs: int
    seed: int
    eval_every: int
    eval_starts: int
    checkpoint_every: int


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
