"""/api/transfers and /api/studies/{id}/transfer: a staged learner against the same learner from scratch.

`changes` (creating one) is guarded by the token when the server has one; `router` reads.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path, Query, Response, status

from server.deps import DatabaseDep, SessionDep, SettingsDep, SupervisorDep
from server.schemas.common import INVALID, NOT_FOUND, WRITE_ERRORS, error
from server.schemas.experiments import TransferCreate
from server.schemas.studies import StudyDetail, TransferPreset, TransferReportOut
from server.services import studies as study_service
from server.services import study_views
from server.services import transfers as service

StudyId = Annotated[int, Path(ge=1, le=2**62, description="the study's id")]

router = APIRouter(tags=["studies"], responses=INVALID)
changes = APIRouter(tags=["studies"], responses=INVALID)


@changes.post(
    "/transfers",
    status_code=status.HTTP_201_CREATED,
    summary="Compare a staged training with training from scratch",
    responses={**WRITE_ERRORS, **NOT_FOUND, 429: error("the server's queue is full")},
)
def create(
    body: TransferCreate, db: DatabaseDep, settings: SettingsDep, supervisor: SupervisorDep, response: Response
) -> StudyDetail:
    """Queue a transfer comparison: the staged experiment of the body (two or more `stages`, the last the
    target world) and beside it the same learners, runs and seed trained in the target world from scratch
    for `scratch_episodes` (default: the stages' sum). Stored as a study of two points; its report is GET
    /api/studies/{id}/transfer. The body is checked as POST /api/experiments checks a staged experiment."""
    study_id = service.create(db, settings, body)
    supervisor.wake()
    response.headers["Location"] = f"/api/studies/{study_id}"
    with db.read() as s:
        return study_views.read(s, study_id)


@router.get("/studies/{study_id}/transfer", summary="A transfer comparison's report", responses={
    **NOT_FOUND, 409: error("the study is not a transfer comparison")})  # fmt: skip
def report(
    study_id: StudyId,
    session: SessionDep,
    threshold: Annotated[
        float,
        Query(
            gt=0,
            le=1,
            description="the level to reach: this fraction of the way from where learning "
            "from scratch starts to its final performance",
        ),  # fmt: skip
    ] = service.DEFAULT_THRESHOLD,
    points: Annotated[int, Query(ge=2, le=10_000, description="points of each aligned curve")] = 100,
) -> TransferReportOut:
    """Per learner, with 95% confidence intervals over runs: final performance in the target world (staged
    and from scratch at equal target episodes), episodes and compute to reach the threshold and what the
    staged training saves (with and without its source episodes), and both curves aligned at the target
    stage's start. Served while it trains, from the episodes stored so far."""
    return service.report(session, study_service.get(session, study_id), threshold, points)


@router.get("/transfer-presets", summary="The follow-up's transfers")
def presets() -> list[TransferPreset]:
    """More obstacles, more noise, another sensor set: a source and a target world each, as stages take them."""
    return service.presets()
