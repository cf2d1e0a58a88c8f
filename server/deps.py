"""Dependency aliases the routers share: the app's state (typed), sessions, the supervisor."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Annotated, TypedDict

from fastapi import Depends, Request
from sqlalchemy.orm import Session

from server.db.engine import Database
from server.executor.supervisor import Supervisor
from server.settings import Settings


class AppState(TypedDict):
    """What the lifespan makes and every request may use (Starlette copies it onto request.state)."""

    db: Database
    supervisor: Supervisor


def _settings(request: Request) -> Settings:
    return request.app.state.settings


def _db(request: Request) -> Database:
    return request.state.db


def _supervisor(request: Request) -> Supervisor:
    return request.state.supervisor


def _read_session(db: Annotated[Database, Depends(_db)]) -> Iterator[Session]:
    # One read transaction per request: a consistent snapshot, even while the supervisor writes.
    with db.read() as session:
        yield session


SettingsDep = Annotated[Settings, Depends(_settings)]
DatabaseDep = Annotated[Database, Depends(_db)]
SupervisorDep = Annotated[Supervisor, Depends(_supervisor)]
SessionDep = Annotated[Session, Depends(_read_session)]
