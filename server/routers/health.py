"""GET /api/health: is the service able to do its work?"""

from __future__ import annotations

from fastapi import APIRouter, Response

from server.deps import DatabaseDep, SettingsDep, SupervisorDep
from server.schemas.catalog import HealthOut
from server.services import health as service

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
    out = service.health(db, settings, supervisor)
    if out.status == "degraded":
        response.status_code = 503
    return out
