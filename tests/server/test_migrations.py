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
    "replay_blocks",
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


def test_upgrading_to_replay_blocks_keeps_every_replay_and_downgrading_gives_them_back(db_url: str) -> None:
    # 0006 moves each stored episode's replay (a row per episode) into its run's blocks: every network's bytes
    # and every generator state must come out as they went in, also across a block's edge and with holes, on
    # both databases (SQLite hands the old JSON column back as text, PostgreSQL as objects).
    import json

    import numpy as np
    from sqlalchemy import create_engine, text

    from server.db import replay_store
    from server.db.engine import Database

    migrate.upgrade(db_url, "0005")
    states = []
    for seed in range(3):
        g = np.random.default_rng(seed)
        g.integers(0, 2**31, size=seed, dtype=np.uint32)  # seed 1 leaves a cached 32-bit half, kept too
        states.append(g.bit_generator.state)
    rows = [
        (7, 0, np.arange(41.0).tobytes(), None),
        (7, 1, np.full(41, -2.5).tobytes(), states[0]),
        (7, 255, None, states[1]),  # the first block's last slot
        (7, 256, np.linspace(0, 1, 41).tobytes(), None),  # the second block's first
        (7, 900, None, None),  # a rule-based episode: only its key
        (8, 3, None, states[2]),
    ]
    engine = create_engine(db_url)
    with engine.begin() as c:
        c.execute(text(
            "INSERT INTO experiments (name, status, cancel_requested, scenario_request, scenario, learners, episodes, "
            "runs_per_learner, seed, eval_every, eval_starts, checkpoint_every, created_at, updated_at) VALUES "
            "('a', 'done', false, '{}', '{}', '[]', 1, 1, 0, 0, 1, 1, '2026-01-01', '2026-01-01')"
        ))  # fmt: skip
        exp = c.execute(text("SELECT id FROM experiments")).scalar_one()
        for run_id in (7, 8):
            c.execute(text(
                "INSERT INTO runs (id, experiment_id, run_index, learner, kind, seed, episodes, status, attempts, "
                f"deaths, episodes_done, resumed_from) VALUES ({run_id}, {exp}, 0, 'x', 'random', 1, 1, 'done', 1, 0, "
                "1, 0)"
            ))  # fmt: skip
        for run_id, episode, network, rng in rows:
            c.execute(
                text("INSERT INTO episode_replays VALUES (:r, :e, :n, :g)"),
                {"r": run_id, "e": episode, "n": network, "g": None if rng is None else json.dumps(rng)},
            )
    migrate.upgrade(db_url)
    database = Database(db_url)
    with database.read() as s:
        for run_id, episode, network, rng in rows:
            replay = replay_store.read(s, run_id, episode)
            assert replay is not None and replay.episode == episode
            assert replay.network == (None if network is None else np.frombuffer(network).tolist())
            assert replay.rng == rng
        assert replay_store.read(s, 7, 2) is None  # a hole stays a hole
        assert replay_store.last_episode(s, 7) == 900 and replay_store.last_episode(s, 8) == 3
        assert s.execute(text("SELECT count(*) FROM replay_blocks")).scalar() == 4
    database.dispose()
    migrate.downgrade(db_url, "0005")
    with engine.begin() as c:
        back = c.execute(text("SELECT run_id, episode, network, rng FROM episode_replays ORDER BY 1, 2")).all()
    engine.dispose()
    decoded = [
        (r, e, None if n is None else bytes(n), json.loads(g) if isinstance(g, str) else g) for r, e, n, g in back
    ]
    assert decoded == rows
