"""The replay store on a real database (SQLite and PostgreSQL): a slot per (run, episode), exact read-back."""

from __future__ import annotations

import numpy as np
import pytest
from sqlalchemy import func, select

from learners.running.curve_arrays import CurveArrays
from learners.running.events import CurvePoints, EpisodePoint, EpisodeReplay
from server.db import replay_store
from server.db.engine import Database
from server.db.models import REPLAY_BLOCK, ReplayBlock


def replay(episode: int, kind: str = "network", scale: float = 1.0) -> EpisodeReplay:
    """The three shapes a replay takes: a network (neuro-evolution), a network and a generator state (the policy
    gradient), a generator state alone (the random driver); rule-based episodes have neither."""
    network = [scale * episode + i / 8 for i in range(41)] if kind in ("network", "both") else None
    g = np.random.default_rng(episode)
    g.integers(0, 2**31, size=episode % 3, dtype=np.uint32)  # odd counts leave a cached 32-bit half
    return EpisodeReplay(episode, network, g.bit_generator.state if kind in ("rng", "both") else None)


@pytest.fixture
def db(two_runs_db: Database) -> Database:
    return two_runs_db


def write(db: Database, run_id: int, replays: list[EpisodeReplay]) -> None:
    with db.write.begin() as s:
        replay_store.write_replays(s, run_id, replays)


def read(db: Database, run_id: int, episode: int) -> EpisodeReplay | None:
    with db.read() as s:
        return replay_store.read(s, run_id, episode)


@pytest.mark.parametrize("kind", ["network", "both", "rng", "none"])
def test_replays_across_block_edges_read_back_exactly(db: Database, kind: str) -> None:
    n = 2 * REPLAY_BLOCK + 9
    for start in range(0, n, 25):  # batches as workers send them, straddling block edges
        write(db, 1, [replay(e, kind) for e in range(start, min(n, start + 25))])
    for e in [0, 1, 3, REPLAY_BLOCK - 1, REPLAY_BLOCK, REPLAY_BLOCK + 1, n - 1]:
        assert read(db, 1, e) == replay(e, kind), e
    assert read(db, 1, n) is None and read(db, 2, 0) is None
    with db.read() as s:
        assert replay_store.last_episode(s, 1) == n - 1 and replay_store.last_episode(s, 2) is None
        assert s.scalar(select(func.count()).select_from(ReplayBlock)) == 3


def test_a_replay_sent_again_overwrites_its_slot_and_holes_stay_holes(db: Database) -> None:
    write(db, 1, [replay(e) for e in range(0, 30, 2)])  # even episodes only
    write(db, 1, [replay(e, "both", scale=-1.0) for e in range(10, 20, 2)])
    assert read(db, 1, 4) == replay(4)
    assert read(db, 1, 12) == replay(12, "both", scale=-1.0)
    assert read(db, 1, 13) is None  # never written
    with db.read() as s:
        assert replay_store.last_episode(s, 1) == 28


def test_in_one_batch_the_later_replay_of_an_episode_wins(db: Database) -> None:
    write(db, 1, [replay(5), replay(6), replay(5, "rng")])
    assert read(db, 1, 5) == replay(5, "rng") and read(db, 1, 6) == replay(6)


def test_points_without_replays_leave_stored_replays_alone(db: Database) -> None:
    write(db, 1, [replay(e) for e in range(10)])
    pts = tuple(EpisodePoint(e, 0.0, False, 1.0, 1.0, 0.0, 0.0) for e in range(10))
    arrays = CurveArrays.of([CurvePoints(pts, (replay(3, "rng"),))])  # one replay for ten points
    with db.write.begin() as s:
        replay_store.write(s, 1, arrays.episodes, arrays.flags, arrays.networks, arrays.rngs)
    assert read(db, 1, 3) == replay(3, "rng") and read(db, 1, 4) == replay(4)


def test_truncating_forgets_exactly_the_replays_from_the_cut(db: Database) -> None:
    for cut in (REPLAY_BLOCK + 100, REPLAY_BLOCK, 0):
        write(db, 1, [replay(e, "both") for e in range(2 * REPLAY_BLOCK + 5)])
        with db.write.begin() as s:
            replay_store.truncate(s, 1, cut)
        with db.read() as s:
            assert replay_store.last_episode(s, 1) == (cut - 1 if cut else None)
        assert read(db, 1, cut) is None
        if cut:
            assert read(db, 1, cut - 1) == replay(cut - 1, "both")
        write(db, 1, [replay(cut, "rng")])  # the resumed run writes on from the cut
        assert read(db, 1, cut) == replay(cut, "rng")


def test_a_network_of_another_size_in_a_block_is_refused_and_changes_nothing(db: Database) -> None:
    write(db, 1, [replay(0)])
    with pytest.raises(ValueError, match="a network of 3 parameters cannot join a block of 41"):
        write(db, 1, [EpisodeReplay(1, [1.0, 2.0, 3.0], None)])
    assert read(db, 1, 1) is None and read(db, 1, 0) == replay(0)


def test_a_generator_other_than_pcg64_is_refused(db: Database) -> None:
    state = np.random.Generator(np.random.MT19937(1)).bit_generator.state
    with pytest.raises(ValueError, match="cannot store a 'MT19937' generator's state; only PCG64"):
        write(db, 1, [EpisodeReplay(0, None, state)])
