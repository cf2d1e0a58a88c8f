"""/api/experiments: create, list, read, cancel, delete, and each experiment's runs.

Two routers: `router` reads, `changes` changes something; the app guards `changes` with the token when the
server has one (server/app.py).
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path, Query, Response, status

from server.deps import DatabaseDep, SessionDep, SettingsDep, SupervisorDep
from server.schemas.common import INVALID, NOT_FOUND, WRITE_ERRORS, Page, error
from server.schemas.experiments import ExperimentCreate, ExperimentDetail, ExperimentSummary, RunOut
from server.services import experiment_views as views
from server.services import experiments as service
from server.status import Status

ExperimentId = Annotated[int, Path(ge=1, le=2**62, description="the experiment's id")]

router = APIRouter(prefix="/experiments", tags=["experiments"], responses=INVALID)
changes = APIRouter(prefix="/experiments", tags=["experiments"], responses=INVALID)


@changes.post(
    "",
    status_code=status.HTTP_201_CREATED,
    summary="Create an experiment",
    responses={
        **WRITE_ERRORS,
        429: error("the server's queue is full; the Retry-After header says when to try again"),
    },
)
def create(
    body: ExperimentCreate, db: DatabaseDep, settings: SettingsDep, supervisor: SupervisorDep, response: Response
) -> ExperimentDetail:
    """Queue an experiment: every learner x `runs` runs of `episodes` episodes on one scenario, or of
    `stages`: a staged training, each stage a scenario and its episodes, the learner carried from one stage
    to the next (a first stage may start from stored networks: `stages[0].start`).

    The scenario is a preset with optional changes; each learner a kind with optional parameters. Anything
    invalid (an unknown preset or learner kind, a parameter out of its range, more episodes or runs than this
    server allows) is a 422 that names each bad field and what is allowed. Run r of every learner gets the
    same seed, derived from the experiment's seed, so all learners meet the same episode starts.
    """
    experiment_id = service.create(db, settings, body)
    supervisor.wake()
    response.headers["Location"] = f"/api/experiments/{experiment_id}"
    with db.read() as s:
        return views.read(s, experiment_id)


@router.get("", summary="List experiments")
def list_experiments(
    session: SessionDep,
    status_: Annotated[Status | None, Query(alias="status", description="only experiments in this status")] = None,
    study: Annotated[int | None, Query(ge=1, le=2**62, description="only the points of this study")] = None,
    standalone: Annotated[
        bool | None, Query(description="true: only experiments of no study; false: only points")
    ] = None,
    limit: Annotated[int, Query(ge=1, le=200)] = 50,
    offset: Annotated[int, Query(ge=0, le=2**62)] = 0,
) -> Page[ExperimentSummary]:
    """Newest first, with each experiment's status and progress (and the study it is a point of, if any)."""
    items, total = service.page(session, status_, limit, offset, study=study, standalone=standalone)
    return Page[ExperimentSummary](items=views.summaries(session, items), total=total, limit=limit, offset=offset)


@router.get("/{experiment_id}", summary="One experiment", responses=NOT_FOUND)
def get_experiment(experiment_id: ExperimentId, session: SessionDep) -> ExperimentDetail:
    """Its configuration (the full scenario, every learner parameter), status and progress: runs and
    episodes done of total, the current rate (episodes per second) and the estimated time to go."""
    return views.read(session, experiment_id)


@changes.post(
    "/{experiment_id}/cancel",
    summary="Cancel an experiment",
    responses={**NOT_FOUND, 409: error("the experiment is a point of a study: cancel the study")},
)
def cancel(experiment_id: ExperimentId, db: DatabaseDep, supervisor: SupervisorDep) -> ExperimentDetail:
    """Queued runs are cancelled at once; running runs stop within seconds and keep every curve point they
    produced. The answer is the experiment as it is then (`cancelled`).

    Cancelling an experiment that has already ended (`done`, `failed` or `cancelled`) changes nothing and
    answers 200 with it as it is, its status saying how it ended: a cancel asks that nothing of it runs any
    more, which holds, and a cancel that crosses the last run's end is not an error to handle."""
    service.cancel(db, supervisor, experiment_id)
    with db.read() as s:
        return views.read(s, experiment_id)


@changes.delete(
    "/{experiment_id}",
    status_code=status.HTTP_204_NO_CONTENT,
    summary="Delete an experiment",
    responses=NOT_FOUND,
)
def delete(experiment_id: ExperimentId, db: DatabaseDep, supervisor: SupervisorDep) -> Response:
    """Delete the experiment with its runs, curves, checkpoints and networks; running workers are killed."""
    service.delete(db, supervisor, experiment_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)


@router.get("/{experiment_id}/runs", summary="An experiment's runs", responses=NOT_FOUND)
def runs(experiment_id: ExperimentId, session: SessionDep) -> list[RunOut]:
    """Every run: learner, seed, status, episodes done, restarts, final performance, network and error."""
    return [RunOut(**r) for r in service.runs(session, experiment_id)]
