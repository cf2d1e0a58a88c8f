"""Learning curves: per learner and episode (or bucket of episodes), statistics over runs, column by column.

Columns rather than rows: a plotting library takes them as they are, and 2000 points x 4 learners stay small.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, Field

from server.schemas.common import SMALL_SAMPLES

Metric = Literal["objective", "reached", "time_s", "path_length_m", "collision_time_s", "noise_level", "spl"]
CI95 = "half-width of the 95% confidence interval of the mean over runs (Student's t, n - 1; null below 2 runs)"


class RunValues(BaseModel):
    run_id: int
    index: int
    values: list[float | None] = Field(description="this run's mean over each bucket (null: no point yet)")


class LearnerCurve(BaseModel):
    learner: str
    kind: str
    runs: int = Field(description="runs of this learner")
    episode: list[int] = Field(description="first episode of each bucket (0-based)")
    episode_last: list[int] = Field(description="last episode of each bucket (= episode without downsampling)")
    mean: list[float] = Field(description="mean over runs and the bucket's episodes")
    std: list[float | None] = Field(
        description="between-run sample standard deviation (n - 1; the root mean of per-episode sample variances; "
        "null with one run)"
    )
    ci95: list[float | None] = Field(description=CI95)
    min: list[float] = Field(description="smallest value of any run in the bucket")
    max: list[float] = Field(description="largest value of any run in the bucket")
    mean_min: list[float] = Field(description="lowest per-episode mean in the bucket (keeps dips visible)")
    mean_max: list[float] = Field(description="highest per-episode mean in the bucket (keeps peaks visible)")
    n: list[int] = Field(description="runs with a value in the bucket")
    run_values: list[RunValues] | None = Field(None, description="per run, when asked for with runs=true")


class StageMark(BaseModel):
    index: int
    first_episode: int = Field(description="the run's episode number of the stage's first episode (a boundary)")
    episodes: int
    preset: str = Field(description="the stage's preset, as posted")


STAGES = "a staged experiment's stages, where each begins (a chart draws a boundary there); null: one scenario"


class CurvesOut(BaseModel):
    experiment_id: int
    metric: Metric
    episodes: int = Field(description="episodes per run in the experiment")
    points: int | None = Field(description="requested points per learner (null: every episode)")
    smooth: int = Field(description="the moving-average window each run's curve was smoothed with (1: none)")
    ema: float | None = Field(None, description="the exponential average's weight each run was smoothed with instead")
    stages: list[StageMark] | None = Field(None, description=STAGES)
    learners: list[LearnerCurve]
    warnings: list[str] = Field(default_factory=list, description=SMALL_SAMPLES)


class LearnerEvaluation(BaseModel):
    learner: str
    kind: str
    runs: int
    episode: list[int] = Field(description="episodes trained when the evaluation ran")
    mean: list[float] = Field(description="mean over runs of the greedy evaluation's mean objective")
    std: list[float | None] = Field(description="sample standard deviation over runs (n - 1; null with one run)")
    ci95: list[float | None] = Field(description=CI95)
    min: list[float]
    max: list[float]
    reached_fraction: list[float] = Field(description="mean over runs of the fraction of starts that reached")
    n: list[int]
    run_values: list[RunValues] | None = None


class EvaluationsOut(BaseModel):
    experiment_id: int
    eval_every: int
    eval_starts: int
    stages: list[StageMark] | None = Field(None, description=STAGES)
    learners: list[LearnerEvaluation]
