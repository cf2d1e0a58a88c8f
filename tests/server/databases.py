"""The databases the storage and service tests run against: SQLite files, and PostgreSQL when a server is given.

EVONAV_TEST_POSTGRES_URL names a PostgreSQL server and a user that may create databases (.ci/setup.d/20-postgres.sh
starts one on loopback and exports it). Each test gets a database of its own, dropped afterwards. Without the URL
the PostgreSQL cases skip, unless EVONAV_REQUIRE_POSTGRES=1 (CI sets it): then they fail, so a CI that lost its
server cannot pass by skipping.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

KINDS = ("sqlite", "postgresql")
URL_VARIABLE = "EVONAV_TEST_POSTGRES_URL"


def postgres_server_url() -> str:
    """The test server's URL, or skip (fail when EVONAV_REQUIRE_POSTGRES=1) when there is none to use."""
    url = os.environ.get(URL_VARIABLE, "")
    if not url:
        _unavailable(f"{URL_VARIABLE} is not set (source .ci/setup.d/20-postgres.sh to start a test server)")
    require_postgres_driver()
    return url


def require_postgres_driver() -> None:
    """Skip (fail when EVONAV_REQUIRE_POSTGRES=1) without psycopg, which a plain `make test` does not install."""
    try:
        import psycopg  # noqa: F401
    except ModuleNotFoundError:
        _unavailable("the PostgreSQL driver is not installed: pip install -e '.[postgres]'")


def _unavailable(problem: str) -> None:
    if os.environ.get("EVONAV_REQUIRE_POSTGRES") == "1":
        pytest.fail(f"EVONAV_REQUIRE_POSTGRES=1 but {problem}")
    pytest.skip(problem)


@contextmanager
def postgres_database() -> Iterator[str]:
    """A new, empty database on the test server; its URL. Dropped afterwards, even with connections left open."""
    from sqlalchemy import create_engine, make_url

    server = make_url(postgres_server_url())
    name = f"evonav_test_{uuid.uuid4().hex[:12]}"
    admin = create_engine(server, isolation_level="AUTOCOMMIT")
    try:
        with admin.connect() as c:
            c.exec_driver_sql(f'CREATE DATABASE "{name}"')
        yield server.set(database=name).render_as_string(hide_password=False)
    finally:
        with admin.connect() as c:
            c.exec_driver_sql(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')
        admin.dispose()


@contextmanager
def database_url(kind: str, directory: Path) -> Iterator[str]:
    """A fresh database of `kind` ("sqlite": a file in `directory`; "postgresql": a database on the test server)."""
    if kind == "sqlite":
        yield f"sqlite:///{directory / 'evonav.db'}"
    elif kind == "postgresql":
        with postgres_database() as url:
            yield url
    else:
        raise ValueError(f"unknown database kind {kind!r}; allowed: {', '.join(KINDS)}")
