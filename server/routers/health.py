"""GET /api/health: is the service able to do its work?"""

from __future__ import annotations

from fastapi import APIRouter, Response
from sqlalchemy import func, select

from learners.version import evonav_version
from server.db.models import RunRecord
from server.deps import SessionDep, SettingsDep, SupervisorDep
from server.schemas.catalog import HealthOut
from server.status import Status

router = APIRouter(tags=["health"])


@router.get(
    "/health",
    summary="Service health",
    responses={503: {"model": HealthOut, "description": "degraded: the supervisor is not running"}},
)
def health(session: SessionDep, settings: SettingsDep, supervisor: SupervisorDep, response: Response) -> HealthOut:
    """The database answers, the supervisor (which starts and records runs) is alive, and how busy it is.

    200 when all is well; 503 (same body) when runs cannot be started or recorded, for health checks to act on.
    """
    if not supervisor.alive:
        response.status_code = 503
    counts = dict(
        session.execute(
            select(RunRecord.status, func.count())
            .where(RunRecord.status.in_([Status.running, Status.queued]))
            .group_by(RunRecord.status)
        ).all()
    )
    return HealthOut(
        status="ok" if supervisor.alive else "degraded",
        version=evonav_version(),
        database="ok",
        supervisor=supervisor.alive,
        workers=settings.workers,
        runs_running=counts.get(Status.running, 0),
        runs_queued=counts.get(Status.queued, 0),
    )
