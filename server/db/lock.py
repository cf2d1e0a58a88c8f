"""One server per database: two supervisors on one database would both resume the same runs.

SQLite: an advisory lock on the file `<database>.lock`. PostgreSQL: a session advisory lock, held by one connection
that stays open for as long as the server runs. Either is released when the process ends, however it ends.

While the server runs, `verify` says whether the database is still ours. SQLite: the file at the database's
path is still the one opened (the same device and inode); a file removed or replaced under a running server
means every write from then on would go to a file nobody will read, or mix two files, so DatabaseLost stops the
server (server/executor/supervisor.py) and refuses every write transaction before it begins (server/db/engine.py).
PostgreSQL: the lock's connection still answers; when it was lost (the server restarted, the network dropped),
the lock went with it and is taken again as soon as the database answers, unless another server took it
meanwhile (DatabaseLost). While the database does not answer, `verify` raises the driver's error (the
supervisor waits, as for any write that fails).
"""

from __future__ import annotations

import contextlib
import fcntl
import logging
import os
from pathlib import Path
from typing import Protocol

from sqlalchemy import Connection, make_url
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.pool import NullPool

from server.db.engine import INSTANCE_LOCK_KEY, dialect_of, make_engine

log = logging.getLogger(__name__)


class DatabaseInUse(RuntimeError):
    pass


class DatabaseLost(RuntimeError):
    """The database is no longer this server's (removed, replaced, or its lock taken): stop, write nothing."""


class DatabaseUnavailable(RuntimeError):
    """The database server cannot be reached (or refuses us): say which and why, not a traceback."""


class DatabaseStillUnavailable(DatabaseUnavailable):
    """While the server runs: the database does not answer yet (the supervisor waits and tries again)."""


class Lock(Protocol):
    def acquire(self) -> None: ...

    def release(self) -> None: ...

    def verify(self) -> None: ...


class InstanceLock:
    """An exclusive advisory lock on `<database>.lock`, released when the process ends, however it ends."""

    def __init__(self, database: Path) -> None:
        self.database = database
        self.path = database.with_name(database.name + ".lock")
        self._fd: int | None = None
        self._identity: tuple[int, int] | None = None  # the database file's (device, inode), once it exists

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

    def verify(self) -> None:
        """Raise DatabaseLost when the file at the database's path is not the one this server opened."""
        try:
            st = os.stat(self.database)
        except FileNotFoundError:
            raise DatabaseLost(f"the database file {self.database} was removed while the server ran") from None
        identity = (st.st_dev, st.st_ino)
        if self._identity is None:
            self._identity = identity  # the first check, after the migrations made the file
        elif identity != self._identity:
            raise DatabaseLost(
                f"the database file {self.database} was replaced while the server ran (another file is at its path)"
            )


class PostgresInstanceLock:
    """pg_try_advisory_lock on a connection of its own: the lock lives exactly as long as that connection."""

    def __init__(self, url: str) -> None:
        self.url = url
        self.where = make_url(url).render_as_string(hide_password=True)
        self._connection: Connection | None = None

    def acquire(self) -> None:
        self._connection = self._take()

    def _take(self) -> Connection:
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
        return connection

    def verify(self) -> None:
        """The lock's connection answers; if it was lost, take the lock again (DatabaseLost if someone else has)."""
        if self._connection is not None:
            try:
                self._connection.exec_driver_sql("SELECT 1")
                self._connection.commit()
                return
            except SQLAlchemyError:
                self.release()  # a dead connection: the session, and the lock with it, are gone
        try:
            self._connection = self._take()
        except DatabaseUnavailable as e:
            raise DatabaseStillUnavailable(str(e)) from None
        except DatabaseInUse:
            raise DatabaseLost(
                f"another evonav server took the database {self.where} while this one's connection was lost"
            ) from None
        log.warning("the connection to %s is back; the one-server lock is ours again", self.where)

    def release(self) -> None:
        if self._connection is not None:
            engine = self._connection.engine
            with contextlib.suppress(SQLAlchemyError):  # a connection lost already needs no closing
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
