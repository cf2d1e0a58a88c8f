"""Studies as clients send and see them: a base experiment and axes; points, results and comparisons."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, JsonValue

from learners.analysis.finals import FINAL_METRICS
from server.limits import described
from server.schemas.common import SMALL_SAMPLES
from server.schemas.experiments import ExperimentCreate, Progress
from server.status import Status

# Dotted segments of [a-z0-9_-] (a learner label may contain dots, so it may span segments).
PATH_PATTERN = r"^[a-z][a-z0-9_]*(\.[a-z0-9_-]+)*$"
MAX_AXES = 8
MAX_AXIS_VALUES = 1000

FinalMetric = Literal[FINAL_METRICS]  # type: ignore[valid-type]


class AxisIn(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)

    path: str = Field(
        min_length=1,
        max_length=200,
        pattern=PATH_PATTERN,
        description="a dotted path into the base experiment's body: `scenario.parameters.obstacles`, "
        "`scenario.noise.level`, `scenario.platform`, `learners.<label>.params.<parameter>`, `episodes`, `seed`, ...",
    )
    values: list[JsonValue] = Field(
        min_length=1,
        max_length=MAX_AXIS_VALUES,
        description="the values the path takes, each checked as the experiment's field would be",
    )


class StudyBase(ExperimentCreate):
    # The base experiment: the body of POST /api/experiments; its name may be left out (points are named from the
    # study's name and their values).

    name: str | None = Field(None, min_length=1, max_length=200, pattern=r"^[^\x00]*$")  # type: ignore[assignment]


class StudyCreate(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra=described(
            lambda limits: (
                f"A study: at most {limits.study_points} points (the product of the axes' lengths) on this server."
            ),
            examples=[
                {
                    "name": "figure 10: obstacle density",
                    "base": {
                        "scenario": {"preset": "density"},
                        "learners": [{"kind": "rule-based"}, {"kind": "neuroevolution"}],
                        "episodes": 2000,
                        "runs": 40,
                        "seed": 0,
                    },
                    "axes": [{"path": "scenario.parameters.obstacles", "values": [0, 5, 10, 15, 20]}],
                }
            ],
        ),
    )

    name: str = Field(min_length=1, max_length=200, pattern=r"^[^\x00]*$", description="any text but NUL characters")
    base: StudyBase
    axes: list[AxisIn] = Field(min_length=1, max_length=MAX_AXES, description="the points are the axes' product")


class Axis(BaseModel):
    path: str
    values: list[JsonValue]


class StudyPoint(BaseModel):
    index: int = Field(description="the point's place in the axes' product (the last axis varies fastest)")
    values: dict[str, JsonValue] = Field(description="the value of each axis path at this point")
    experiment_id: int
    name: str
    status: Status
    progress: Progress


class StudySummary(BaseModel):
    id: int
    name: str
    status: Status
    axes: list[Axis]
    point_count: int = Field(description="the number of points (one experiment each)")
    learners: list[str] = Field(description="the base experiment's learner labels")
    preset: str
    created_at: datetime
    updated_at: datetime
    finished_at: datetime | None
    progress: Progress = Field(description="over every point: runs and episodes done of total, rate, ETA")


class StudyDetail(StudySummary):
    base: dict[str, Any] = Field(description="the base experiment as posted")
    points: list[StudyPoint] = Field(description="every point with its axis values, experiment, status, progress")


class RateBasis(BaseModel):
    kind: str
    episodes_per_s: float | None = Field(description="one worker's measured episodes per second for this kind")
    runs_measured: int = Field(description="finished runs the rate is measured over")


class StudyEstimate(BaseModel):
    points: int
    runs: int = Field(description="runs in all: points x learners x runs")
    episodes: int = Field(description="episodes in all")
    workers: int
    rates: list[RateBasis] = Field(description="per learner kind, from this server's recently finished runs")
    estimate_s: float | None = Field(
        description="seconds to train every run with all workers and no other work (null: no rate measured yet)"
    )
    other_runs: int = Field(description="runs queued or running for other work; a study shares the workers with it")
    basis: str = Field(description="how the estimate was made, in words")


class Stats(BaseModel):
    n: int = Field(description="finished runs with a value")
    mean: float | None
    sd: float | None = Field(description="sample standard deviation over runs (null below 2 runs)")
    ci95_low: float | None = Field(description="95% confidence interval of the mean, Student's t over runs")
    ci95_high: float | None


class ResultRow(BaseModel):
    point: int
    experiment_id: int | None
    values: dict[str, JsonValue]
    learner: str
    kind: str
    runs: int = Field(description="runs of this learner at this point (finished or not)")
    n: int = Field(description="finished runs with a value of the chosen metric")
    mean: float | None
    sd: float | None = Field(description="sample standard deviation over runs (null below 2 runs)")
    ci95_low: float | None = Field(description="95% confidence interval of the mean, Student's t over runs")
    ci95_high: float | None
    metrics: dict[str, Stats] = Field(description="the same statistics for every final metric")


class MetricOut(BaseModel):
    name: str
    label: str
    unit: str
    higher_is_better: bool


class ResultsOut(BaseModel):
    study_id: int
    metric: str = Field(description="whose statistics the rows' n, mean, sd and ci95 are")
    definition: str = Field(description="how a run's final metrics are defined")
    metrics: list[MetricOut]
    axes: list[str] = Field(description="the axis paths, in order")
    rows: list[ResultRow]
    warnings: list[str] = Field(default_factory=list, description=SMALL_SAMPLES)


class CompareRow(BaseModel):
    point: int
    experiment_id: int | None
    values: dict[str, JsonValue]
    a: Stats
    b: Stats
    n_a: int
    n_b: int
    difference: float | None = Field(description="mean(a) - mean(b)")
    ci95_low: float | None = Field(description="Welch's 95% interval of the difference (null below 2 runs each)")
    ci95_high: float | None
    df: float | None = Field(description="Welch-Satterthwaite degrees of freedom")
    verdict: Literal["exceeds", "matches", "below"] | None = Field(
        description="exceeds: the interval lies above 0; below: under 0; matches: it contains 0 (no difference "
        "shown); null: too few finished runs"
    )
    better: str | None = Field(description="the better learner by the verdict and the metric's direction")


class CompareOut(BaseModel):
    study_id: int
    metric: str
    higher_is_better: bool
    a: str
    b: str
    counts: dict[str, int] = Field(description="points per verdict (undecided: too few runs)")
    rows: list[CompareRow]
    warnings: list[str] = Field(default_factory=list, description=SMALL_SAMPLES)


class PointCurve(BaseModel):
    learner: str
    kind: str
    runs: int
    episode: list[int] = Field(description="first episode of each bucket")
    episode_last: list[int]
    mean: list[float | None] = Field(description="mean over runs (smoothed with `smooth`)")
    ci95: list[float | None] = Field(description="half-width of the 95% confidence interval of the mean")
    n: list[int] = Field(description="runs with a value in the bucket")


class PointCurves(BaseModel):
    point: int
    experiment_id: int
    episodes: int
    learners: list[PointCurve]


class StudyCurvesOut(BaseModel):
    study_id: int
    metric: str
    points: int
    smooth: int
    items: list[PointCurves]


class TransferPreset(BaseModel):
    name: str
    description: str
    source: dict[str, Any] = Field(description="the source world, as a stage's scenario")
    target: dict[str, Any] = Field(description="the target world, as a stage's scenario")


class TransferReportOut(BaseModel):
    """Staged against from scratch in the target world, per learner (learners/analysis/transfer.py says exactly how)."""

    study_id: int
    staged_experiment_id: int = Field(description="point 0: the staged experiment")
    scratch_experiment_id: int = Field(description="point 1: the same learners from scratch in the target world")
    status: Status
    learners: list[dict[str, Any]] = Field(
        description="per learner: target_episodes, scratch_episodes, source_episodes, final_performance (staged, "
        "scratch, difference with Welch's 95% CI and relative), initial_performance (the first 10% of the target "
        "episodes: staged, scratch, difference), threshold (fraction, scratch_start, "
        "scratch_final, level), episodes_to_threshold (staged, scratch, saving, saving_with_source; each n, "
        "mean, sd, ci95_low, ci95_high), compute_to_threshold (simulated_s, wall_s), and curves aligned at the "
        "target stage's start (episode, mean, ci95 per side)"
    )
