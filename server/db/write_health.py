"""Can the database write? The supervisor's last write says; health, experiments and studies show it.

A write that fails (a full disk, a read-only file, a lock held too long, a database server gone) is not an error
to log and forget: the supervisor holds the events it could not write, stops taking new ones from the workers
(they pause on their full pipes) and tries again until the write goes through (server/executor/supervisor.py).
Meanwhile this says why, in words: `/api/health` answers 503 with it, and every experiment and study with runs
waiting says it in its progress. The supervisor logs each change of state once, not each retry.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from datetime import datetime

from sqlalchemy.exc import DBAPIError
from sqlalchemy.orm import Session

from server.db.base import utcnow

# The driver's words (SQLite's and PostgreSQL's, lower case) for each reason a write fails, first match wins.
_REASONS = (
    ("disk full", ("database or disk is full", "no space left on device", "disk quota exceeded")),
    ("read-only", ("readonly database", "read-only", "read only")),
    ("locked", ("database is locked", "lock timeout", "deadlock detected")),
    ("gone", ("was removed", "was replaced")),
    (
        "unreachable",
        (
            "connection refused",
            "server closed the connection",
            "terminating connection",
            "connection is closed",
            "could not connect",
            "the database system is shutting down",
            "the database system is starting up",
            "consuming input failed",
            "connection timeout",
            "no connection to the server",
        ),
    ),
    ("I/O error", ("disk i/o error", "input/output error")),
)


@dataclass(frozen=True)
class Stall:
    """Writing fails: `reason` in a word or two (disk full, read-only, locked, unreachable, ...), the driver's
    own message, and since when."""

    reason: str
    message: str
    since: datetime

    def describe(self) -> str:
        return f"the database cannot write ({self.reason}: {self.message}) since {self.since:%Y-%m-%d %H:%M:%S} UTC"


def explain(error: BaseException) -> tuple[str, str]:
    """(reason, message) for a failed write: the driver's first line, and what it means."""
    original = error.orig if isinstance(error, DBAPIError) and error.orig is not None else error
    message = (str(original).strip().splitlines() or [type(original).__name__])[0]
    if isinstance(error, DBAPIError) and error.connection_invalidated:
        return "unreachable", message
    lowered = message.lower()
    for reason, phrases in _REASONS:
        if any(p in lowered for p in phrases):
            return reason, message
    return "error", message


class WriteHealth:
    """The writer's state, shared by the supervisor thread (which sets it) and the API's threads (which read it)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._stall: Stall | None = None

    @property
    def stall(self) -> Stall | None:
        with self._lock:
            return self._stall

    def failed(self, error: BaseException) -> tuple[Stall, bool]:
        """A write failed: the stall, and whether that is news (first failure, or another reason than before)."""
        reason, message = explain(error)
        with self._lock:
            news = self._stall is None or self._stall.reason != reason
            if news:
                self._stall = Stall(reason, message, utcnow())
            assert self._stall is not None
            return self._stall, news

    def recovered(self) -> Stall | None:
        """A write went through: the stall it ends (None if there was none)."""
        with self._lock:
            ended, self._stall = self._stall, None
            return ended


def of(session: Session) -> Stall | None:
    """The stall of the database `session` reads (Database puts its WriteHealth in every session's info)."""
    health = session.info.get("write_health")
    return health.stall if isinstance(health, WriteHealth) else None
