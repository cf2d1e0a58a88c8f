"""Is the service able to do its work: the database answers and writes, the supervisor is alive, how busy it is."""

from __future__ import annotations

from sqlalchemy import func, select
from sqlalchemy.exc import DBAPIError

from learners.algorithms.version import evonav_version
from server.db import write_health
from server.db.engine import Database
from server.db.models import RunRecord
from server.executor.supervisor import Supervisor
from server.schemas.catalog import HealthOut
from server.settings import Settings
from server.status import Status


def health(db: Database, settings: Settings, supervisor: Supervisor) -> HealthOut:
    """`status` is "degraded" when runs cannot be started or recorded; `database` says why in a word or two."""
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
