"""PostgreSQL as the service's database: migrations, one server per database, the writer's turn, read snapshots,
and what the API does with input SQLite would take but PostgreSQL would not.

The storage tests (tests/server/test_curve_store.py, test_recorder.py) and the service tests with workers that
die, servers that restart and runs that are cancelled (test_durability.py, test_cancel.py) run on both databases;
these cover what only PostgreSQL has.
"""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator

import pytest
from alembic import command
from databases import postgres_database, require_postgres_driver
from server_harness import LiveServer, experiment_body, free_port
from sqlalchemy import create_engine, func, inspect, select, text

from server.db import migrate
from server.db.engine import Database
from server.db.models import Base, ExperimentRecord

TABLES = set(Base.metadata.tables)  # every model's table, as the migrations must make them


@pytest.fixture
def pg_url() -> Iterator[str]:
    with postgres_database() as url:
        yield url


@pytest.fixture
def pg(pg_url: str) -> Iterator[Database]:
    migrate.upgrade(pg_url)
    db = Database(pg_url)
    yield db
    db.dispose()


def tables(url: str) -> set[str]:
    engine = create_engine(url)
    try:
        return set(inspect(engine).get_table_names())
    finally:
        engine.dispose()


def new_experiment(s, name: str = "e") -> ExperimentRecord:
    exp = ExperimentRecord(name=name, scenario_request={}, scenario={}, learners=[], episodes=1, runs_per_learner=1,
                     seed=2**62, eval_every=0, eval_starts=1, checkpoint_every=10)  # fmt: skip
    s.add(exp)
    return exp


def test_migrations_upgrade_downgrade_and_match_the_models(pg_url: str) -> None:
    migrate.upgrade(pg_url)
    assert tables(pg_url) == TABLES | {"alembic_version"}
    command.check(migrate.alembic_config(pg_url))  # raises when autogenerate would find a difference
    migrate.upgrade(pg_url)  # at head already: nothing to do
    migrate.downgrade(pg_url)
    assert tables(pg_url) == {"alembic_version"}
    migrate.upgrade(pg_url)
    assert tables(pg_url) == TABLES | {"alembic_version"}


def test_ids_are_never_reused_and_times_come_back_in_utc(pg: Database) -> None:
    with pg.write.begin() as s:
        first = new_experiment(s)
        s.flush()
        first_id = first.id
        s.delete(first)
    with pg.write.begin() as s:
        second = new_experiment(s)
        s.flush()
        assert second.id > first_id  # like SQLite's AUTOINCREMENT: a deleted experiment's URL stays dead
    with pg.read() as s:
        exp = s.scalars(select(ExperimentRecord)).one()
        assert exp.created_at.utcoffset() is not None and exp.created_at.utcoffset().total_seconds() == 0
        assert exp.seed == 2**62


def test_write_transactions_take_turns(pg: Database) -> None:
    """A write transaction may read, then write: a second writer waits until the first has committed."""
    order: list[str] = []
    first_has_read = threading.Event()

    def first() -> None:
        with pg.write.begin() as s:
            n = s.scalar(select(func.count()).select_from(ExperimentRecord))
            first_has_read.set()
            time.sleep(0.5)  # the second writer tries now, and must wait
            new_experiment(s, name=f"first saw {n}")
            order.append("first committed")

    t = threading.Thread(target=first)
    t.start()
    assert first_has_read.wait(10)
    with pg.write.begin() as s:
        n = s.scalar(select(func.count()).select_from(ExperimentRecord))
        order.append(f"second saw {n}")
    t.join()
    assert order == ["first committed", "second saw 1"]


def test_a_read_transaction_is_one_snapshot(pg: Database) -> None:
    with pg.read() as reader:
        before = reader.scalar(select(func.count()).select_from(ExperimentRecord))
        with pg.write.begin() as s:
            new_experiment(s)
        assert reader.scalar(select(func.count()).select_from(ExperimentRecord)) == before  # the request's snapshot
        with pytest.raises(Exception, match="read-only"):
            reader.execute(text("DELETE FROM experiments"))  # readers never write by accident
    with pg.read() as s:
        assert s.scalar(select(func.count()).select_from(ExperimentRecord)) == before + 1


def serve(url: str, tmp_path, **env: str) -> subprocess.CompletedProcess[str]:
    """`evonav serve` against `url`, expected to refuse to start (the timeout catches one that does not)."""
    import os

    environ = {k: v for k, v in os.environ.items() if not k.startswith("EVONAV_")}
    environ |= {"EVONAV_DATABASE_URL": url, "EVONAV_DATA_DIR": str(tmp_path), **env}
    return subprocess.run([sys.executable, "-m", "server.cli", "serve", "--port", str(free_port())], env=environ,
                          capture_output=True, text=True, timeout=60)  # fmt: skip


def test_one_server_per_database(live_server: Callable[..., LiveServer], pg_url: str, tmp_path) -> None:
    server = live_server(database_url=pg_url)
    second = serve(pg_url, tmp_path)
    assert second.returncode == 2
    assert "another evonav server is using the database" in second.stderr and "Traceback" not in second.stderr
    server.stop()
    third = live_server(database_url=pg_url)  # the lock went with the first server's connection
    assert third.get("/api/health").json()["status"] == "ok"


def test_an_unreachable_database_is_a_clear_error(tmp_path) -> None:
    require_postgres_driver()  # without it, the clear error is the missing driver's (tested in test_settings)
    url = f"postgresql+psycopg://evonav:secret@127.0.0.1:{free_port()}/evonav"
    result = serve(url, tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "cannot use the database postgresql+psycopg://evonav:***@127.0.0.1" in result.stderr
    assert "secret" not in result.stderr  # a log is no place for a password


def test_a_missing_driver_says_how_to_install_it(tmp_path) -> None:
    # Stand in for an install without psycopg, whether or not this one has it: its import fails as a missing one's.
    shadow = tmp_path / "no-driver"
    shadow.mkdir()
    (shadow / "psycopg.py").write_text("raise ModuleNotFoundError(\"No module named 'psycopg'\", name='psycopg')\n")
    result = serve(f"postgresql+psycopg://evonav@127.0.0.1:{free_port()}/evonav", tmp_path, PYTHONPATH=str(shadow))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "pip install 'evonav[postgres]'" in result.stderr


def test_input_sqlite_would_take_is_a_4xx_on_postgresql(live_server: Callable[..., LiveServer], pg_url: str) -> None:
    server = live_server(database_url=pg_url)
    for path in ("/api/experiments/9999999999", "/api/experiments/4611686018427387904/runs",
                 "/api/networks/9999999999"):  # fmt: skip
        assert server.get(path).status_code == 404, path  # not an integer overflow
    assert server.get("/api/networks", params={"experiment": 9999999999}).json()["total"] == 0
    r = server.post("/api/experiments", json=experiment_body(name="nul\x00byte"))
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "name"]
    r = server.get("/api/networks", params={"learner": "\x91_\xb6\x00"})  # found by schemathesis: was a 500
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["query", "learner"]
    exp = server.create(experiment_body(name="ünïcødé ✓", learners=[{"kind": "rule-based"}], runs=1, episodes=5))
    assert server.wait_status(exp["id"], {"done"}, timeout=60)["name"] == "ünïcødé ✓"
