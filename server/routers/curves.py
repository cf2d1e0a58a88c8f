"""/api/experiments/{id}/curves and /evaluations: learning curves over runs, as JSON columns or CSV."""

from __future__ import annotations

from typing import Annotated, Literal

import orjson
from fastapi import APIRouter, Path, Query, Response

from server.deps import SessionDep
from server.schemas.common import INVALID, NOT_FOUND
from server.schemas.curves import CurvesOut, EvaluationsOut, Metric
from server.services import curves as service
from server.services import experiments

router = APIRouter(prefix="/experiments", tags=["curves"], responses=INVALID)

ExperimentId = Annotated[int, Path(ge=1, le=2**62, description="the experiment's id")]
Format = Annotated[Literal["json", "csv"], Query(alias="format", description="JSON columns or CSV rows")]
PerRun = Annotated[bool, Query(description="also each run's values")]
CSV = {"text/csv": {"schema": {"type": "string"}}}


def _respond(result: dict, fmt: str, columns: tuple[str, ...], name: str) -> Response:
    if fmt == "csv":
        headers = {"Content-Disposition": f'inline; filename="{name}.csv"'}
        return Response(service.to_csv(result, columns), media_type="text/csv", headers=headers)
    # orjson writes the numpy columns directly (NaN as null): the endpoint's time is the query, not the JSON.
    return Response(orjson.dumps(result, option=orjson.OPT_SERIALIZE_NUMPY), media_type="application/json")


@router.get(
    "/{experiment_id}/curves",
    summary="Learning curves",
    response_model=CurvesOut,
    responses={**NOT_FOUND, 200: {"content": CSV, "description": "per learner and episode (or bucket)"}},
)
def curves(
    experiment_id: ExperimentId,
    session: SessionDep,
    fmt: Format = "json",
    points: Annotated[
        int | None, Query(ge=2, le=1_000_000, description="downsample to about this many points per learner")
    ] = None,
    metric: Annotated[Metric, Query(description="which per-episode value")] = "objective",
    runs: PerRun = False,
    smooth: Annotated[
        int, Query(ge=1, le=100_000, description="a trailing moving average of each run over this many episodes")
    ] = 1,
    ema: Annotated[
        float | None,
        Query(ge=0, lt=1, description="instead of smooth: TensorBoard's exponential average with this weight"),
    ] = None,
) -> Response:
    """Per learner and episode: the mean, standard deviation, min and max over runs and the number of runs
    (the paper's curves are the mean objective over runs). Served while the experiment trains, too: a run's
    points appear as it reports them, and `n` says how many runs each point has.

    With `points=N`, episodes are cut into N buckets of equal width over the whole experiment; each bucket keeps
    its extremes: min and max over every run's values, and mean_min and mean_max of the per-episode mean.
    `ci95` is the half-width of the 95% confidence interval of the mean over runs (Student's t). With
    `smooth=W`, each run's curve is a trailing moving average over W episodes before any of this (the paper's
    figures are smoothed), so the bands are those of the smoothed curves; with `ema=W` instead, each run's curve
    is TensorBoard's debiased exponential moving average with weight W on the past (0.9: about the last ten
    episodes). Asking for both is a 422.

    Metrics: `objective` (equation 1), `reached` (1: the episode reached the destination), `time_s`,
    `path_length_m`, `collision_time_s`, `noise_level`, `spl` (success weighted by path length, with the straight
    line from the start to the goal circle as the shortest path).
    """
    exp = experiments.get(session, experiment_id)
    result = service.learning_curves(session, exp, metric, points, runs, smooth, service.one_smoothing(smooth, ema))
    return _respond(result, fmt, service.CURVE_COLUMNS, f"experiment-{exp.id}-{metric}")


@router.get(
    "/{experiment_id}/evaluations",
    summary="Greedy evaluation curves",
    response_model=EvaluationsOut,
    responses={**NOT_FOUND, 200: {"content": CSV, "description": "per learner and evaluation"}},
)
def evaluations(
    experiment_id: ExperimentId, session: SessionDep, fmt: Format = "json", runs: PerRun = False
) -> Response:
    """Every `eval_every` episodes each run drives its best policy so far greedily from fixed evaluation starts;
    per learner and evaluation: the mean, standard deviation, min and max over runs of that evaluation's mean
    objective, and the mean fraction of starts that reached the destination. A curve free of exploration."""
    exp = experiments.get(session, experiment_id)
    result = service.evaluation_curves(session, exp, runs)
    return _respond(result, fmt, service.EVALUATION_COLUMNS, f"experiment-{exp.id}-evaluations")
