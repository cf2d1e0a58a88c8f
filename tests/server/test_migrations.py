"""Alembic: an empty database upgrades to head and downgrades to base, and the models match the migrations."""

from __future__ import annotations

import sqlite3
from pathlib import Path

from alembic import command
from alembic.script import ScriptDirectory

from server.db import migrate
from server.db.models import Base

TABLES = {
    "studies",
    "experiments",
    "runs",
    "curve_blocks",
    "evaluation_points",
    "checkpoints",
    "networks",
    "episode_replays",
}


def tables(path: Path) -> set[str]:
    with sqlite3.connect(path) as c:
        rows = c.execute("SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'")
        return {name for (name,) in rows}


def test_upgrade_an_empty_database_to_head_and_downgrade_to_base(tmp_path: Path) -> None:
    db = tmp_path / "evonav.db"
    url = f"sqlite:///{db}"
    migrate.upgrade(url)
    assert tables(db) == TABLES | {"alembic_version"}
    head = ScriptDirectory.from_config(migrate.alembic_config(url)).get_current_head()
    with sqlite3.connect(db) as c:
        assert c.execute("SELECT version_num FROM alembic_version").fetchone() == (head,)
    migrate.upgrade(url)  # already at head: nothing to do, nothing breaks
    migrate.downgrade(url)
    assert tables(db) == {"alembic_version"}
    migrate.upgrade(url)  # and back up again
    assert tables(db) == TABLES | {"alembic_version"}


def test_models_match_the_migrations(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'evonav.db'}"
    migrate.upgrade(url)
    command.check(migrate.alembic_config(url))  # raises when autogenerate would find a difference


def test_constraints_are_named_by_the_convention() -> None:
    # Batch migrations on SQLite rebuild tables; unnamed constraints could not be found again to alter them.
    for table in Base.metadata.tables.values():
        for constraint in table.constraints:
            assert constraint.name, f"{table.name}: unnamed {type(constraint).__name__}"


def test_the_database_has_foreign_keys_wal_and_a_busy_timeout(tmp_path: Path) -> None:
    from sqlalchemy import text

    from server.db.engine import Database

    url = f"sqlite:///{tmp_path / 'evonav.db'}"
    migrate.upgrade(url)
    db = Database(url)
    with db.read() as s:
        assert s.execute(text("PRAGMA foreign_keys")).scalar() == 1
        assert s.execute(text("PRAGMA journal_mode")).scalar() == "wal"
        assert s.execute(text("PRAGMA busy_timeout")).scalar() >= 1000
    db.dispose()


def test_upgrading_to_studies_keeps_every_row_and_never_reuses_an_id(tmp_path: Path) -> None:
    # 0003 rebuilds SQLite's experiments table (copy and move): its rows, their runs and the AUTOINCREMENT
    # sequence must survive, or a deleted experiment's id (and URL) would be handed out again.
    db = tmp_path / "evonav.db"
    url = f"sqlite:///{db}"
    migrate.upgrade(url, "0002")
    experiment = (
        "INSERT INTO experiments (name, status, cancel_requested, scenario_request, scenario, learners, episodes, "
        "runs_per_learner, seed, eval_every, eval_starts, checkpoint_every, created_at, updated_at) VALUES "
        "(?, 'done', 0, '{}', '{}', '[]', 1, 1, 0, 0, 1, 1, '2026-01-01', '2026-01-01')"
    )
    with sqlite3.connect(db) as c:
        for name in ("a", "b", "c"):
            c.execute(experiment, (name,))
        c.execute(
            "INSERT INTO runs (experiment_id, run_index, learner, kind, seed, episodes, status, attempts, deaths, "
            "episodes_done, resumed_from) VALUES (2, 0, 'x', 'random', 1, 1, 'done', 1, 0, 1, 0)"
        )
        c.execute("DELETE FROM experiments WHERE id = 3")
    migrate.upgrade(url)
    with sqlite3.connect(db) as c:
        assert c.execute("SELECT id, name, study_id FROM experiments ORDER BY id").fetchall() == [
            (1, "a", None),
            (2, "b", None),
        ]
        assert c.execute("SELECT experiment_id FROM runs").fetchall() == [(2,)]
        c.execute(experiment, ("d",))
        assert c.execute("SELECT id FROM experiments WHERE name = 'd'").fetchone() == (4,)  # not 3 again
        schema = c.execute("SELECT sql FROM sqlite_master WHERE name = 'experiments'").fetchone()[0]
        assert "AUTOINCREMENT" in schema
    migrate.downgrade(url, "0002")
    with sqlite3.connect(db) as c:
        c.execute("DELETE FROM experiments WHERE name = 'd'")
        c.execute(experiment, ("e",))
        assert c.execute("SELECT id FROM experiments WHERE name = 'e'").fetchone() == (5,)
