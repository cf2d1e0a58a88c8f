"""The FastAPI application: settings in, routers mounted, and a lifespan that owns the database and the workers.

Start-up migrates the database to the newest schema, takes the one-server-per-database lock, puts back in the
queue whatever a previous server left running (it resumes from its checkpoints) and starts the supervisor.
Shut-down asks every worker to stop and leaves their runs queued for the next start.
"""

from __future__ import annotations

import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from functools import partial
from typing import Any

import anyio
from fastapi import APIRouter, Depends, FastAPI

from learners.algorithms.version import evonav_version
from server import api_docs, error_handlers
from server.deps import AppState
from server.limits import BindLimits, Limits, RequestSizeLimit, bound
from server.live import pages, relay
from server.live import routes as live_routes
from server.live.exports import Exporter
from server.live.hub import FrameHub
from server.live.viewer import LiveView
from server.machinery import Machinery
from server.routers import (
    catalog,
    compare,
    curves,
    experiments,
    figures,
    health,
    networks,
    scenario_preview,
    studies,
    transfers,
    web,
)
from server.schemas.common import UNAUTHORIZED
from server.security import require_token
from server.settings import Settings
from server.timing import ServerTiming

log = logging.getLogger(__name__)

DESCRIPTION = """\
Run, watch and compare robot-navigation learning experiments: the system of Knudson & Tumer, *Adaptive
navigation for autonomous robots*. An experiment runs learners (neuro-evolution, policy gradient, and the
rule-based and random baselines) on one scenario for a number of runs and episodes; the service queues its runs
to worker processes, stores their learning curves, greedy evaluations and converged networks, and survives
workers and servers that die (runs resume from their checkpoints).

Errors are `{"detail": ...}`; an invalid field is a 422 whose detail lists each problem with its `loc` and `msg`.
When the server has a token (EVONAV_API_TOKEN), requests that change something need `Authorization: Bearer`.
"""


@asynccontextmanager
async def lifespan(app: FastAPI) -> AsyncIterator[AppState]:
    settings: Settings = app.state.settings
    frames = FrameHub()  # the live view's frames of watched runs (server/live/hub.py)
    app.state.fatal = None

    def stop_serving(message: str) -> None:
        # The database is not ours any more (server/db/lock.py): the server stops; `evonav serve` says why.
        app.state.fatal = message
        stop = getattr(app.state, "stop_serving", None)
        if stop is not None:
            stop()

    machinery = await anyio.to_thread.run_sync(
        partial(Machinery.open, settings, frames=frames.offer, on_fatal=stop_serving)
    )
    db, supervisor = machinery.db, machinery.supervisor
    frames.connect(supervisor.watch)
    if machinery.start():
        log.info("resuming %d runs left running by the previous server", supervisor.recovered)
    # The live view (server/live): viser on a loopback port of its own, reached through /viser on this one.
    app.state.frames = frames
    app.state.live = LiveView(db, frames, port=settings.live_port)
    app.state.exporter = Exporter()
    await anyio.to_thread.run_sync(app.state.live.start)
    try:
        yield {"db": db, "supervisor": supervisor}
    finally:
        await anyio.to_thread.run_sync(app.state.live.stop)
        await anyio.to_thread.run_sync(app.state.exporter.stop)
        await anyio.to_thread.run_sync(machinery.close)


def document_limits(app: FastAPI, limits: Limits) -> None:
    """The OpenAPI document is made with this server's limits bound, so its request schemas carry them (the
    dashboard's form reads them there)."""
    make = app.openapi

    def openapi() -> dict[str, Any]:
        with bound(limits):
            return make()

    app.openapi = openapi  # type: ignore[method-assign]


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or Settings()
    app = FastAPI(
        title="evonav",
        version=evonav_version(),
        description=DESCRIPTION,
        lifespan=lifespan,
        docs_url=None,  # served by server/api_docs.py from this machine, not from a CDN
        redoc_url=None,
        openapi_tags=[
            {"name": "experiments", "description": "experiments and their runs"},
            {"name": "studies", "description": "sweeps over any setting: points, results with confidence intervals"},
            {"name": "curves", "description": "learning curves and greedy evaluations over runs"},
            {"name": "networks", "description": "converged networks and their files"},
            {"name": "catalog", "description": "what can be run: presets and learner kinds"},
            {"name": "live", "description": "replays of stored episodes and networks, and their exports"},
            {"name": "health", "description": "is the service working"},
        ],
    )
    app.state.settings = settings
    error_handlers.install(app)
    limits = Limits.of(settings)
    app.add_middleware(BindLimits, limits=limits)
    app.add_middleware(RequestSizeLimit, max_bytes=settings.max_request_bytes)
    app.add_middleware(ServerTiming)
    document_limits(app, limits)
    # The guard only exists when there is a token, so the OpenAPI document says exactly what the server demands:
    # the operations that change something, and their 401, only then.
    guard = [Depends(require_token)] if settings.token() else []
    unauthorized = UNAUTHORIZED if guard else {}
    api = APIRouter(prefix="/api")
    api.include_router(health.router)
    api.include_router(catalog.router)
    for resource in (experiments, studies, transfers):
        api.include_router(resource.router)
        api.include_router(resource.changes, dependencies=guard, responses=unauthorized)
    api.include_router(curves.router)
    api.include_router(figures.router)
    api.include_router(networks.router)
    api.include_router(compare.router)
    api.include_router(scenario_preview.router)
    api.include_router(live_routes.router)
    app.include_router(api)
    app.include_router(relay.router)
    app.include_router(pages.router)
    api_docs.install(app)
    web.install(app)
    return app
