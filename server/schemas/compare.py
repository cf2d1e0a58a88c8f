"""Several experiments side by side: what differs between them, and each learner's final performance."""

from __future__ import annotations

from pydantic import BaseModel, Field

from server.schemas.common import SMALL_SAMPLES

Value = float | int | str | bool | None


class FinalPerformance(BaseModel):
    learner: str
    kind: str
    runs: int = Field(description="runs of this learner")
    n: int = Field(description="runs that have a final performance (finished runs)")
    mean: float | None = Field(description="mean over runs of the final performance (null: no run finished)")
    std: float | None = Field(description="sample standard deviation over runs (n - 1; null below 2 runs)")
    min: float | None
    max: float | None
    ci95_low: float | None = Field(description="95% confidence interval of the mean (Student's t; null below 2 runs)")
    ci95_high: float | None


class ComparedExperiment(BaseModel):
    id: int
    name: str
    status: str
    episodes: int
    parameters: dict[str, Value] = Field(
        description="the experiment's settings, flattened: scenario fields by dotted path (lists by their length "
        "as <path>.count, e.g. obstacles.count), learners.<label>.<parameter>, episodes, runs, seed"
    )
    final: list[FinalPerformance]


class ComparisonOut(BaseModel):
    differing: list[str] = Field(description="parameters whose values are not the same in every experiment")
    numeric: list[str] = Field(description="the differing parameters that are numbers in every experiment")
    final_performance: str = Field(description="how a run's final performance is defined")
    experiments: list[ComparedExperiment]
    warnings: list[str] = Field(default_factory=list, description=SMALL_SAMPLES)
