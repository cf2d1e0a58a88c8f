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
