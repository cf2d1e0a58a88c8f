"""GET /api/health: is the service able to do its work?"""

from __future__ import annotations

from fastapi import APIRouter, Response
from sqlalchemy import func, select
from sqlalchemy.exc import DBAPIError

from learners.version import evonav_version
from server.db import write_health
from server.db.models import RunRecord
from server.deps import DatabaseDep, SettingsDep, SupervisorDep
from server.schemas.catalog import HealthOut
from server.status import Status

router = APIRouter(tags=["health"])


@router.get(
    "/health",
    summary="Service health",
    responses={503: {"model": HealthOut, "description": "degraded: the database cannot write, or no supervisor"}},
)
def health(db: DatabaseDep, settings: SettingsDep, supervisor: SupervisorDep, response: Response) -> HealthOut:
    """The database answers and writes, the supervisor (which starts and records runs) is alive, how busy it is.

    200 when all is well; 503 (same body) when runs cannot be started or recorded, for health checks to act on:
    `database` says why in a word or two (disk full, read-only, locked, unreachable, gone) and `problem` in words.
    That the database writes is what the supervisor's last write said (it retries a failed one every few
    seconds, so this turns back to ok by itself once the disk has room again or the database server is back).
    """
    database, problem = "ok", None
    stall = db.health.stall
    if stall is not None:
        database, problem = stall.reason, stall.describe() + "; training is paused and carries on by itself"
    counts: dict[str, int] | None = None
    try:
        with db.read() as session:
            counts = dict(
                session.execute(
                    select(RunRecord.status, func.count())
                    .where(RunRecord.status.in_([Status.running, Status.queued]))
                    .group_by(RunRecord.status)
                ).all()
            )
    except DBAPIError as e:
        reason, message = write_health.explain(e)
        database, problem = reason, f"the database cannot be read ({reason}: {message})"
    if not supervisor.alive and problem is None:
        database = "ok" if supervisor.fatal is None else "gone"
        problem = supervisor.fatal or "the supervisor has stopped: no run is started or recorded"
    degraded = problem is not None or not supervisor.alive
    if degraded:
        response.status_code = 503
    return HealthOut(
        status="degraded" if degraded else "ok",
        version=evonav_version(),
        database=database,
        problem=problem,
        supervisor=supervisor.alive,
        workers=settings.workers,
        runs_running=None if counts is None else counts.get(Status.running, 0),
        runs_queued=None if counts is None else counts.get(Status.queued, 0),
    )
