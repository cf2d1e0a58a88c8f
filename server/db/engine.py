"""Engines and sessions. SQLite is set up on every new connection: foreign keys, WAL, a busy timeout.

Two engines on the same file: readers (the API's GET handlers) open plain deferred transactions; the writer
(the executor's event pump and the handlers that change something) opens `BEGIN IMMEDIATE`, so a write
transaction takes the write lock up front and waits its turn under the busy timeout instead of failing with
"database is locked" when it upgrades from reading to writing.
"""

from __future__ import annotations

from typing import Any

from sqlalchemy import Engine, create_engine, event
from sqlalchemy.orm import Session, sessionmaker

BUSY_TIMEOUT_MS = 10_000


def make_engine(url: str, *, immediate: bool = False, foreign_keys: bool = True, **kwargs: Any) -> Engine:
    engine = create_engine(url, **kwargs)
    if engine.dialect.name != "sqlite":
        return engine

    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_connection: Any, _record: Any) -> None:
        # The driver's own transaction handling begins late and never for DDL; we issue BEGIN ourselves.
        dbapi_connection.isolation_level = None
        cursor = dbapi_connection.cursor()
        cursor.execute(f"PRAGMA foreign_keys = {'ON' if foreign_keys else 'OFF'}")
        cursor.execute("PRAGMA journal_mode = WAL")  # readers never block the writer, nor it them
        cursor.execute("PRAGMA synchronous = NORMAL")  # durable across process crashes (WAL), fast commits
        cursor.execute(f"PRAGMA busy_timeout = {BUSY_TIMEOUT_MS}")
        cursor.close()

    @event.listens_for(engine, "begin")
    def _on_begin(connection: Any) -> None:
        connection.exec_driver_sql("BEGIN IMMEDIATE" if immediate else "BEGIN")

    return engine


class Database:
    """The reader and writer engines of one database, with their session factories."""

    def __init__(self, url: str, *, readers: int = 8) -> None:
        self.url = url
        self.writer = make_engine(url, immediate=True, pool_size=2, max_overflow=4)
        self.reader = make_engine(url, pool_size=readers, max_overflow=4 * readers)
        self.write: sessionmaker[Session] = sessionmaker(self.writer, expire_on_commit=False)
        self.read: sessionmaker[Session] = sessionmaker(self.reader, expire_on_commit=False)

    def dispose(self) -> None:
        self.writer.dispose()
        self.reader.dispose()
