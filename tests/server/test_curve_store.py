"""The compact curve store on a real database (SQLite and PostgreSQL): one slot per (run, episode), overwrite."""

from __future__ import annotations

import numpy as np
import pytest
from sqlalchemy import func, select

from learners.running.events import EpisodePoint
from server.db import curve_store
from server.db.engine import Database
from server.db.models import CURVE_BLOCK, CURVE_METRICS, CurveBlock, ExperimentRecord


def point(episode: int, objective: float | None = None) -> EpisodePoint:
    value = float(episode) if objective is None else objective
    return EpisodePoint(episode, value, bool(episode % 2), time_s=1.5, path_length_m=2.0, collision_time_s=0.1,
                        noise_level=0.05)  # fmt: skip


@pytest.fixture
def db(two_runs_db: Database) -> Database:
    return two_runs_db


def write(db: Database, run_id: int, points: list[dict]) -> int:
    with db.write.begin() as s:
        return curve_store.write_points(s, run_id, points)


def read(db: Database, run_id: int, metric: str = "objective") -> np.ndarray:
    with db.read() as s:
        return curve_store.read_run(s, run_id, metric)


def test_points_across_block_boundaries_read_back_in_order(db: Database) -> None:
    n = 2 * CURVE_BLOCK + 17
    for start in range(0, n, 25):  # batches as workers send them, straddling block edges
        assert write(db, 1, [point(e) for e in range(start, min(n, start + 25))]) == min(n, start + 25)
    np.testing.assert_array_equal(read(db, 1), np.arange(n, dtype=float))
    np.testing.assert_array_equal(read(db, 1, "reached"), np.arange(n) % 2)
    with db.read() as s:
        assert s.scalar(select(func.count()).select_from(CurveBlock)) == 3
    assert read(db, 2).size == 0


def test_a_point_sent_again_overwrites_its_slot(db: Database) -> None:
    write(db, 1, [point(e) for e in range(30)])
    write(db, 1, [point(e, objective=-1.0) for e in range(20, 30)])
    values = read(db, 1)
    assert values.size == 30
    np.testing.assert_array_equal(values[20:], -1.0)
    np.testing.assert_array_equal(values[:20], np.arange(20.0))


def test_truncate_forgets_everything_from_an_episode_on(db: Database) -> None:
    n = CURVE_BLOCK + 40
    write(db, 1, [point(e) for e in range(n)])
    write(db, 2, [point(e) for e in range(n)])
    for keep in (CURVE_BLOCK + 10, CURVE_BLOCK, 7, 0):
        with db.write.begin() as s:
            curve_store.truncate(s, 1, keep)
        np.testing.assert_array_equal(read(db, 1), np.arange(keep, dtype=float))
        for m in CURVE_METRICS:
            assert read(db, 1, m).size == keep
    assert read(db, 2).size == n  # the other run is untouched


def test_a_gap_reads_as_nan_never_as_a_value(db: Database) -> None:
    write(db, 1, [point(e) for e in range(5)])
    write(db, 1, [point(e) for e in range(8, 10)])
    values = read(db, 1)
    assert np.isnan(values[5:8]).all()
    np.testing.assert_array_equal(values[[0, 4, 8, 9]], [0, 4, 8, 9])


def test_read_experiment_returns_every_run_and_rejects_unknown_metrics(db: Database) -> None:
    write(db, 1, [point(e) for e in range(10)])
    write(db, 2, [point(e, objective=2.0 * e) for e in range(4)])
    with db.read() as s:
        data = curve_store.read_experiment(s, 1)
        with pytest.raises(ValueError, match="allowed"):
            curve_store.read_experiment(s, 1, "weights")
    assert set(data) == {1, 2}
    np.testing.assert_array_equal(data[2], [0.0, 2.0, 4.0, 6.0])


def test_points_of_a_deleted_run_go_with_it(db: Database) -> None:
    write(db, 1, [point(e) for e in range(10)])
    with db.write.begin() as s:
        s.delete(s.get_one(ExperimentRecord, 1))
    with db.read() as s:
        assert s.scalar(select(func.count()).select_from(CurveBlock)) == 0
