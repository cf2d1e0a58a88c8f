"""Engines and sessions for SQLite (the default, one file) and PostgreSQL (EVONAV_DATABASE_URL=postgresql+psycopg://).

Two engines on one database: readers (the API's GET handlers) and the writer (the executor's event pump and the
handlers that change something). The code above this module was written for one rule: write transactions run
one at a time and may read, then write, without anyone writing in between. Each dialect keeps that rule:

- SQLite, set up on every new connection (foreign keys, WAL, a busy timeout): the writer opens `BEGIN IMMEDIATE`,
  so a write transaction takes the write lock up front and waits its turn under the busy timeout instead of
  failing with "database is locked" when it upgrades from reading to writing.
- PostgreSQL: the writer's transactions first take one transaction-scoped advisory lock, so they queue like
  SQLite's (without it, a run deleted while its events are recorded fails the recording with a stale row). Readers
  run read-only at REPEATABLE READ: one snapshot per request, as SQLite's deferred transactions give.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from sqlalchemy import Engine, create_engine, event, make_url
from sqlalchemy.orm import Session, sessionmaker

from server.db.write_health import WriteHealth

BUSY_TIMEOUT_MS = 10_000
# Advisory lock keys (any 64-bit numbers, the same in every evonav): one for the writer's turn, one held by the
# server that owns the database (server/db/lock.py). Advisory locks are per database, so databases never collide.
WRITER_LOCK_KEY = 0x65766F6E6176_01  # "evonav", 1
INSTANCE_LOCK_KEY = 0x65766F6E6176_02


def dialect_of(url: str) -> str:
    return make_url(url).get_backend_name()


def make_engine(
    url: str, *, immediate: bool = False, snapshot: bool = False, foreign_keys: bool = True, **kwargs: Any
) -> Engine:
    """An engine for `url`. `immediate`: its transactions write, one at a time; `snapshot`: they only read, each
    from one snapshot (see the module's note)."""
    dialect = dialect_of(url)
    if dialect == "postgresql":
        return _postgresql_engine(url, immediate=immediate, snapshot=snapshot, **kwargs)
    engine = create_engine(url, **kwargs)
    if dialect != "sqlite":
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


def _postgresql_engine(url: str, *, immediate: bool, snapshot: bool, **kwargs: Any) -> Engine:
    # A server restarted under us leaves dead connections in the pool: test each before use.
    kwargs.setdefault("pool_pre_ping", True)
    if immediate:
        engine = create_engine(url, **kwargs)

        @event.listens_for(engine, "begin")
        def _take_the_writer_turn(connection: Any) -> None:
            # Released by the transaction's commit or rollback, however it ends. Before the first statement, so
            # (at READ COMMITTED) everything this transaction reads is what the previous writer committed.
            connection.exec_driver_sql(f"SELECT pg_advisory_xact_lock({WRITER_LOCK_KEY})")

        return engine
    if not snapshot:
        return create_engine(url, **kwargs)
    return create_engine(
        url, isolation_level="REPEATABLE READ", execution_options={"postgresql_readonly": True}, **kwargs
    )


class Database:
    """The reader and writer engines of one database, with their session factories.

    `health` says whether the writer can write (the supervisor keeps it; server/db/write_health.py); every
    session carries it in its `info`, so what reads progress can say why it stands still. `guard`, when given,
    runs before every write transaction and every new connection, and raises when the database is no longer this
    server's (an SQLite file removed or replaced: server/db/lock.py), so nothing is ever written to another file
    than the one we opened.
    """

    def __init__(self, url: str, *, readers: int = 8, guard: Callable[[], None] | None = None) -> None:
        self.url = url
        self.dialect = dialect_of(url)
        self.health = WriteHealth()
        self.writer = make_engine(url, immediate=True, pool_size=2, max_overflow=4)
        self.reader = make_engine(url, snapshot=True, pool_size=readers, max_overflow=4 * readers)
        if guard is not None:
            event.listen(self.writer, "begin", lambda _connection: guard(), insert=True)
            for engine in (self.writer, self.reader):
                # Before connecting, too: SQLite opening a path that is gone would make a new, empty database
                # there, and one opening a replaced file would pair it with the old file's write-ahead log.
                event.listen(engine, "do_connect", lambda *_args: guard())
        info = {"write_health": self.health}
        self.write: sessionmaker[Session] = sessionmaker(self.writer, expire_on_commit=False, info=info)
        self.read: sessionmaker[Session] = sessionmaker(self.reader, expire_on_commit=False, info=info)

    def dispose(self) -> None:
        self.writer.dispose()
        self.reader.dispose()
