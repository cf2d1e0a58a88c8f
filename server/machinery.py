"""What runs runs, without HTTP: the store opened (locked, migrated), the executor, the recorder and the supervisor.

`evonav serve` (server/app.py's lifespan) and the command line's runner (server/cli/runner.py) both start it, so
a run trained by either goes through the same executor, events, recorder and database, and a fault is handled
the same way in both (docs/service.md, "How it works: the durability model"). Opening it puts back in the queue
whatever the last holder of the database left running; closing it asks every worker to stop and leaves their
runs queued for the next opening, which resumes them from their checkpoints.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from server.db import migrate
from server.db.engine import Database
from server.db.lock import InstanceLock, Lock, instance_lock
from server.executor import choice
from server.executor.events import Frame
from server.executor.recorder import Recorder
from server.executor.supervisor import Supervisor
from server.settings import Settings


@dataclass
class Machinery:
    db: Database
    supervisor: Supervisor
    lock: Lock | None

    @classmethod
    def open(
        cls,
        settings: Settings,
        *,
        frames: Callable[[int, Frame], None] | None = None,
        on_fatal: Callable[[str], None] | None = None,
    ) -> Machinery:
        """Take the one-holder-per-database lock, migrate, start the executor and the supervisor (blocking:
        Ray takes seconds to start)."""
        lock = instance_lock(settings.database_url, settings.sqlite_path)
        if lock is not None:
            lock.acquire()
        try:
            migrate.upgrade(settings.database_url)
            if lock is not None:
                lock.verify()  # SQLite: the file the migrations made is the one written from here on
            # SQLite: every write transaction first checks that the file is still the one opened (a stat, no
            # I/O); PostgreSQL's check is a round trip, so only the supervisor makes it, once a second.
            db = Database(settings.database_url, guard=lock.verify if isinstance(lock, InstanceLock) else None)
            supervisor = Supervisor(
                Recorder(db, retry_limit=settings.retry_limit),
                choice.build(settings),
                workers=settings.workers,
                grace_s=settings.cancel_grace_s,
                frames=frames,
                guard=None if lock is None else lock.verify,
                on_fatal=on_fatal,
            )
        except BaseException:
            if lock is not None:
                lock.release()
            raise
        return cls(db, supervisor, lock)

    def start(self) -> int:
        """Start the supervisor; the number of runs it put back in the queue to resume."""
        self.supervisor.start()
        return self.supervisor.recovered

    def close(self) -> None:
        """Stop every worker cooperatively (their runs resume at the next opening), then let the database go."""
        self.supervisor.stop()
        self.db.dispose()
        if self.lock is not None:
            self.lock.release()
