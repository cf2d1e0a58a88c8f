"""One server per database: two supervisors on one database would both resume the same runs.

SQLite: an advisory lock on the file `<database>.lock`. PostgreSQL: a session advisory lock, held by one connection
that stays open for as long as the server runs. Either is released when the process ends, however it ends.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path
from typing import Protocol

from sqlalchemy import Connection, make_url
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.pool import NullPool

from server.db.engine import INSTANCE_LOCK_KEY, dialect_of, make_engine


class DatabaseInUse(RuntimeError):
    pass


class DatabaseUnavailable(RuntimeError):
    """The database server cannot be reached (or refuses us): say which and why, not a traceback."""


class Lock(Protocol):
    def acquire(self) -> None: ...

    def release(self) -> None: ...


class InstanceLock:
    """An exclusive advisory lock on `<database>.lock`, released when the process ends, however it ends."""

    def __init__(self, database: Path) -> None:
        self.path = database.with_name(database.name + ".lock")
        self._fd: int | None = None

    def acquire(self) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o600)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise DatabaseInUse(f"another evonav server is using {self.path.with_suffix('')}") from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


class PostgresInstanceLock:
    """pg_try_advisory_lock on a connection of its own: the lock lives exactly as long as that connection."""

    def __init__(self, url: str) -> None:
        self.url = url
        self.where = make_url(url).render_as_string(hide_password=True)
        self._connection: Connection | None = None

    def acquire(self) -> None:
        try:
            engine = make_engine(self.url, poolclass=NullPool)
        except ModuleNotFoundError as e:
            raise DatabaseUnavailable(
                f"PostgreSQL needs its driver ({e.name} is not installed): pip install 'evonav[postgres]'"
            ) from None
        try:
            connection = engine.connect()
            got = connection.exec_driver_sql(f"SELECT pg_try_advisory_lock({INSTANCE_LOCK_KEY})").scalar()
            connection.commit()  # a session lock outlives the transaction; an open transaction would hold a snapshot
        except SQLAlchemyError as e:
            engine.dispose()
            reason = str(getattr(e, "orig", None) or e).strip().splitlines()[0]
            raise DatabaseUnavailable(f"cannot use the database {self.where}: {reason}") from None
        if not got:
            connection.close()
            engine.dispose()
            raise DatabaseInUse(f"another evonav server is using the database {self.where}")
        self._connection = connection

    def release(self) -> None:
        if self._connection is not None:
            engine = self._connection.engine
            self._connection.close()  # ends the session, and with it the lock
            engine.dispose()
            self._connection = None


def instance_lock(url: str, sqlite_path: Path | None) -> Lock | None:
    """The lock for this database (None for one no other process can open: SQLite in memory)."""
    if sqlite_path is not None:
        return InstanceLock(sqlite_path)
    if dialect_of(url) == "postgresql":
        return PostgresInstanceLock(url)
    return None
