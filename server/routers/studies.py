"""/api/studies: sweeps launched as one unit; their points, progress, results with confidence, comparisons.

Two routers, as for experiments: `router` reads (and estimates, which changes nothing), `changes` changes
something and is guarded by the token when the server has one.
"""

from __future__ import annotations

from typing import Annotated, Literal

import orjson
from fastapi import APIRouter, Path, Query, Response, status

from server.deps import DatabaseDep, SessionDep, SettingsDep, SupervisorDep
from server.schemas.common import INVALID, NOT_FOUND, WRITE_ERRORS, Page, error
from server.schemas.curves import Metric as CurveMetric
from server.schemas.studies import (
    CompareOut,
    FinalMetric,
    ResultsOut,
    StudyCreate,
    StudyCurvesOut,
    StudyDetail,
    StudyEstimate,
    StudySummary,
)
from server.services import curves as curve_service
from server.services import studies as service
from server.services import study_reports as reports
from server.services import study_views as views
from server.status import Status

StudyId = Annotated[int, Path(ge=1, le=2**62, description="the study's id")]
Metric = Annotated[FinalMetric, Query(description="the final metric whose statistics the rows' n, mean, sd, ci95 are")]
CSV = {"text/csv": {"schema": {"type": "string"}}}
LATEX = {"application/x-tex": {"schema": {"type": "string"}}}

# No prefix: the estimate is a resource of its own (/study-estimate), so that no path under /studies/{id} can be
# mistaken for it.
router = APIRouter(tags=["studies"], responses=INVALID)
changes = APIRouter(tags=["studies"], responses=INVALID)


@changes.post(
    "/studies",
    status_code=status.HTTP_201_CREATED,
    summary="Create a study",
    responses={
        **WRITE_ERRORS,
        429: error("the server's queue is full; the Retry-After header says when to try again"),
    },
)
def create(
    body: StudyCreate, db: DatabaseDep, settings: SettingsDep, supervisor: SupervisorDep, response: Response
) -> StudyDetail:
    """Queue a sweep as one unit: a base experiment (the body of POST /api/experiments) and axes, each a
    dotted `path` into that body and its `values`; every point of the axes' product becomes one experiment.

    Paths: `scenario.parameters.obstacles`, `scenario.noise.level`, `scenario.platform`, `scenario.preset`,
    `learners.<label>.params.<parameter>` (a learner by its label, its kind when it has none), `episodes`,
    `runs`, `seed`, `eval_every`, `eval_starts`. Every point is checked before anything is created: a bad path
    is a 422 at `["body", "axes", i, "path"]`, a bad value at `["body", "axes", i, "values", j]` with what is
    allowed, too many points (this server's `max_study_points`) at the longest axis. Every point uses the base
    seed, so point k of two studies with one seed meets the same start positions (and so does every point:
    common random numbers along the axes).
    """
    study_id = service.create(db, settings, body)
    supervisor.wake()
    response.headers["Location"] = f"/api/studies/{study_id}"
    with db.read() as s:
        return views.read(s, study_id)


@router.post("/study-estimate", summary="Check and estimate a study", responses={**WRITE_ERRORS})
def estimate(body: StudyCreate, session: SessionDep, settings: SettingsDep) -> StudyEstimate:
    """Everything POST /api/studies checks (the same 422s), without creating anything: the number of points,
    runs and episodes, and the time they would take from this server's measured episode rates."""
    return service.estimate(session, settings, body)


@router.get("/studies", summary="List studies")
def list_studies(
    session: SessionDep,
    status_: Annotated[Status | None, Query(alias="status", description="only studies in this status")] = None,
    limit: Annotated[int, Query(ge=1, le=200)] = 50,
    offset: Annotated[int, Query(ge=0, le=2**62)] = 0,
) -> Page[StudySummary]:
    """Newest first, with each study's status and progress over all its points."""
    items, total = service.page(session, status_, limit, offset)
    return Page[StudySummary](items=views.summaries(session, items), total=total, limit=limit, offset=offset)


@router.get("/studies/{study_id}", summary="One study", responses=NOT_FOUND)
def get_study(study_id: StudyId, session: SessionDep) -> StudyDetail:
    """The base experiment, the axes, every point (its axis values, experiment, status and progress), and the
    progress over all points: runs and episodes done of total, the current rate and the estimated time to go."""
    return views.read(session, study_id)


@changes.post("/studies/{study_id}/cancel", summary="Cancel a study", responses=NOT_FOUND)
def cancel(study_id: StudyId, db: DatabaseDep, supervisor: SupervisorDep) -> StudyDetail:
    """Every point's queued runs are cancelled at once, running ones within seconds (keeping what they
    produced). Cancelling a study that has already ended (`done`, `failed` or `cancelled`) changes nothing
    and answers 200 with it as it is, its status saying how it ended (as for an experiment's cancel)."""
    service.cancel(db, supervisor, study_id)
    with db.read() as s:
        return views.read(s, study_id)


@changes.delete(
    "/studies/{study_id}", status_code=status.HTTP_204_NO_CONTENT, summary="Delete a study", responses=NOT_FOUND
)
def delete(study_id: StudyId, db: DatabaseDep, supervisor: SupervisorDep) -> Response:
    """Delete the study and every experiment it made, with their runs, curves and networks; workers are killed."""
    service.delete(db, supervisor, study_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)


@router.get(
    "/studies/{study_id}/results",
    summary="A study's results with confidence intervals",
    response_model=ResultsOut,
    responses={**NOT_FOUND, 200: {"content": {**CSV, **LATEX}, "description": "a row per point and learner"}},
)
def results(
    study_id: StudyId,
    session: SessionDep,
    fmt: Annotated[
        Literal["json", "csv", "latex"],
        Query(alias="format", description="JSON rows, CSV, or a booktabs LaTeX table (mean [95% CI] and n)"),
    ] = "json",
    metric: Metric = "final_performance",
) -> Response:
    """A row per point and learner: the axis values, `learner`, and over the finished runs `n`, `mean`, `sd`
    (sample), `ci95_low` and `ci95_high` (Student's t over runs) of `metric` (default: the final performance,
    a run's mean objective over its last 10% of episodes); under `metrics`, the same for the success rate,
    collision time, episode time, path length, SPL and the final greedy evaluation. Served while it trains:
    `n` counts the runs finished so far. CSV has the same numbers, a column per axis and `<metric>_<stat>`;
    `format=latex`, a booktabs table for a paper: a row per point and learner, `metric`'s mean [95% CI] and n."""
    study = service.get(session, study_id)
    if fmt == "csv":
        headers = {"Content-Disposition": f'inline; filename="study-{study.id}-results.csv"'}
        return Response(reports.results_table(session, study, metric), media_type="text/csv", headers=headers)
    if fmt == "latex":
        headers = {"Content-Disposition": f'inline; filename="study-{study.id}-{metric}.tex"'}
        table = reports.results_latex_table(session, study, metric)
        return Response(table, media_type="application/x-tex", headers=headers)
    return Response(reports.results(session, study, metric).model_dump_json(), media_type="application/json")


@router.get("/studies/{study_id}/curves", summary="Every point's learning curves", response_model=StudyCurvesOut,
            responses=NOT_FOUND)  # fmt: skip
def curves(
    study_id: StudyId,
    session: SessionDep,
    points: Annotated[int, Query(ge=2, le=2000, description="buckets per curve")] = 60,
    metric: Annotated[CurveMetric, Query(description="which per-episode value")] = "objective",
    smooth: Annotated[int, Query(ge=1, le=100_000, description="moving-average window, episodes")] = 1,
) -> Response:
    """Per point and learner, the mean over runs of `metric` by bucket of episodes (and its 95% interval): the
    small multiples of the study page, for every point in one request. Served while the study trains."""
    study = service.get(session, study_id)
    items = curve_service.study_curves(session, study.id, service.point_experiments(session, study), metric,
                                       points, smooth)  # fmt: skip
    body = {"study_id": study.id, "metric": metric, "points": points, "smooth": smooth, "items": items}
    return Response(orjson.dumps(body, option=orjson.OPT_SERIALIZE_NUMPY), media_type="application/json")


@router.get("/studies/{study_id}/compare", summary="Learner against learner, per point", responses=NOT_FOUND)
def compare(
    study_id: StudyId,
    session: SessionDep,
    a: Annotated[str, Query(min_length=1, max_length=40, description="a learner's label")],
    b: Annotated[str, Query(min_length=1, max_length=40, description="another learner's label")],
    metric: Metric = "final_performance",
) -> CompareOut:
    """Per point: mean(a) - mean(b) of `metric` over finished runs with Welch's 95% confidence interval, and
    the verdict: `exceeds` when the whole interval is above 0, `below` when it is below 0, `matches` when it
    contains 0 (no difference shown at this number of runs); null with fewer than 2 finished runs each.
    `better` reads the verdict with the metric's direction (less collision time is better)."""
    return reports.compare(session, service.get(session, study_id), a, b, metric)
