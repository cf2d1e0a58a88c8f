"""Fixtures: a live server per test (a factory) or per module; the machinery is in server_harness.py."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from databases import KINDS, database_url
from server_harness import LiveServer, server_factory

from server.db import migrate
from server.db.engine import Database
from server.db.models import ExperimentRecord, RunRecord


@pytest.fixture(params=KINDS)
def db_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    """A fresh, empty database: an SQLite file, and in a second case a PostgreSQL database (see databases.py)."""
    with database_url(request.param, tmp_path) as url:
        yield url


@pytest.fixture
def two_runs_db(db_url: str) -> Iterator[Database]:
    """A migrated fresh database holding one experiment of two runs (ids 1 and 2), for the stores' tests."""
    migrate.upgrade(db_url)
    database = Database(db_url)
    with database.write.begin() as s:
        exp = ExperimentRecord(name="e", scenario_request={}, scenario={}, learners=[], episodes=1000,
                               runs_per_learner=2, seed=0, eval_every=0, eval_starts=1,
                               checkpoint_every=10)  # fmt: skip
        exp.runs = [RunRecord(run_index=i, learner="l", kind="random", seed=i, episodes=1000) for i in range(2)]
        s.add(exp)
    yield database
    database.dispose()


@pytest.fixture
def server_database(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str | None]:
    """The database of the servers live_server starts: None (an SQLite file in each one's data directory) unless
    the module says `pytest.mark.parametrize("server_database", KINDS, indirect=True)`: then each test also runs
    with a PostgreSQL database."""
    kind = getattr(request, "param", "sqlite")
    if kind == "sqlite":
        yield None
        return
    with database_url(kind, tmp_path) as url:
        yield url


@pytest.fixture
def live_server(tmp_path: Path, server_database: str | None) -> Iterator[Callable[..., LiveServer]]:
    """A factory: live_server(**settings) starts a server on its own data directory under tmp_path."""
    with server_factory(tmp_path, server_database) as make:
        yield make


@pytest.fixture(scope="module")
def shared_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    """One server for the tests of a module that do not stop it."""
    server = LiveServer(tmp_path_factory.mktemp("shared"))
    server.start()
    yield server
    server.kill_group()
