"""Episode replays, stored compactly: blocks of REPLAY_BLOCK episodes per run, an array per field.

An episode's replay (learners.running.events.EpisodeReplay) is the network that drove it (41 float64 for the paper's
2-10-1) and, when the policy drew from the learner's generator while driving, the generator's state at the
episode's start. Episode e of a run lives in block e // REPLAY_BLOCK at slot e % REPLAY_BLOCK, so each
(run, episode) has one place, as in server/db/curve_store.py: a replay sent again overwrites its slot, and a slot
never written is not there (its flag byte is 0). The arrays are learners/running/curve_arrays.py's: a flag byte, a
network row and a 40-byte generator state per slot.

Why blocks and not a row per episode: a row cost SQLite about 10 us to insert and SQLAlchemy as much again, so
replays were a third of what recording an episode cost the server (benchmarks/recorder_apply.py); a block is
rewritten a few times a second per running run, whatever the episode rate.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from sqlalchemy import Row, delete, select, update
from sqlalchemy.orm import Session

from learners.running.curve_arrays import RNG_DTYPE, STORED, latest_rows, replay_arrays, replay_at
from learners.running.events import EpisodeReplay
from server.db.blocks import Merge, write_blocks
from server.db.models import REPLAY_BLOCK, ReplayBlock

NETWORK_DTYPE = np.dtype("<f8")
TABLE = ReplayBlock.__table__
_COLUMNS = (TABLE.c.block, TABLE.c.count, TABLE.c.flags, TABLE.c.network_size, TABLE.c.networks, TABLE.c.rngs)


@dataclass
class Block:
    """One block's arrays, a row per slot (learners.running.curve_arrays.CurveArrays' replay fields)."""

    flags: np.ndarray  # uint8
    networks: np.ndarray | None  # (slots, parameters) float64; None: no slot has a network
    rngs: np.ndarray | None  # RNG_DTYPE; None: no slot has a generator

    @classmethod
    def empty(cls) -> Block:
        return cls(np.zeros(0, np.uint8), None, None)

    @classmethod
    def decode(cls, row: Row[Any] | Any) -> Block:
        count = row.count
        flags = np.frombuffer(row.flags, np.uint8, count=count).copy()
        networks = None
        if row.networks is not None:
            networks = np.frombuffer(row.networks, NETWORK_DTYPE).reshape(-1, row.network_size)[:count].copy()
        rngs = None if row.rngs is None else np.frombuffer(row.rngs, RNG_DTYPE, count=count).copy()
        return cls(flags, networks, rngs)

    def encode(self) -> dict[str, Any]:
        return {
            "count": len(self.flags),
            "flags": self.flags.tobytes(),
            "network_size": None if self.networks is None else self.networks.shape[1],
            "networks": None if self.networks is None else self.networks.astype(NETWORK_DTYPE, copy=False).tobytes(),
            "rngs": None if self.rngs is None else self.rngs.tobytes(),
        }

    def put(self, slots: np.ndarray, flags: np.ndarray, networks: np.ndarray | None, rngs: np.ndarray | None) -> None:
        """Store rows of replays at `slots` (each overwrites its slot; `slots` without repeats)."""
        self._grow(max(len(self.flags), int(slots.max()) + 1))
        self.flags[slots] = flags
        if networks is not None:
            if self.networks is None:
                self.networks = np.zeros((len(self.flags), networks.shape[1]))
            elif self.networks.shape[1] != networks.shape[1]:
                raise ValueError(
                    f"a network of {networks.shape[1]} parameters cannot join a block of {self.networks.shape[1]}"
                )
            self.networks[slots] = networks
        if rngs is not None:
            if self.rngs is None:
                self.rngs = np.zeros(len(self.flags), RNG_DTYPE)
            self.rngs[slots] = rngs

    def _grow(self, size: int) -> None:
        extra = size - len(self.flags)
        if extra <= 0:
            return
        self.flags = np.concatenate([self.flags, np.zeros(extra, np.uint8)])
        if self.networks is not None:
            self.networks = np.concatenate([self.networks, np.zeros((extra, self.networks.shape[1]))])
        if self.rngs is not None:
            self.rngs = np.concatenate([self.rngs, np.zeros(extra, RNG_DTYPE)])

    def replay(self, episode: int, slot: int) -> EpisodeReplay | None:
        if slot >= len(self.flags) or not self.flags[slot] & STORED:
            return None
        return replay_at(episode, self.flags, self.networks, self.rngs, slot)

    def truncated(self, count: int) -> Block:
        cut = None if self.networks is None else self.networks[:count]
        return Block(self.flags[:count], cut, None if self.rngs is None else self.rngs[:count])


def write(
    session: Session,
    run_id: int,
    episodes: np.ndarray,
    flags: np.ndarray,
    networks: np.ndarray | None,
    rngs: np.ndarray | None,
) -> None:
    """Store one run's replays, a row each (`write_runs`)."""
    write_runs(session, {run_id: Rows(episodes, flags, networks, rngs)})


@dataclass(frozen=True)
class Rows:
    """Replays of one run, a row each: learners.running.curve_arrays.CurveArrays' fields."""

    episodes: np.ndarray
    flags: np.ndarray
    networks: np.ndarray | None
    rngs: np.ndarray | None


def write_runs(session: Session, runs: Mapping[int, Rows]) -> None:
    """Store replays of several runs (a later row of an episode wins, and a row whose flags lack STORED is no
    replay and leaves its slot as it was), rewriting each block touched with one set of statements for all
    of them (server/db/blocks.py)."""
    parts = {}
    for run_id, rows in runs.items():
        if (part := _merging(rows)) is not None:
            parts[run_id] = part
    write_blocks(session, TABLE, parts, REPLAY_BLOCK)


def _merging(given: Rows) -> tuple[np.ndarray, Merge] | None:
    """A run's episodes that have a replay (each once, its latest row) and how to merge them into a block."""
    stored = np.flatnonzero(given.flags & STORED)
    rows = stored[latest_rows(given.episodes[stored])]
    if not len(rows):
        return None
    episodes, flags = given.episodes[rows], given.flags[rows]
    networks = None if given.networks is None else given.networks[rows]
    rngs = None if given.rngs is None else given.rngs[rows]

    def merge(block: int, row: Any, mine: np.ndarray) -> dict[str, Any]:
        arrays = Block.empty() if row is None else Block.decode(row)
        arrays.put(
            episodes[mine] - block * REPLAY_BLOCK,
            flags[mine],
            None if networks is None else networks[mine],
            None if rngs is None else rngs[mine],
        )
        return arrays.encode()

    return episodes, merge


def write_replays(session: Session, run_id: int, replays: Sequence[EpisodeReplay]) -> None:
    """Store `EpisodeReplay`s (as `write` does)."""
    episodes = np.array([r.episode for r in replays], dtype=np.int64)
    write(session, run_id, episodes, *replay_arrays(replays))


def read(session: Session, run_id: int, episode: int) -> EpisodeReplay | None:
    """Episode `episode`'s replay, or None when it is not stored."""
    block, slot = divmod(episode, REPLAY_BLOCK)
    row = session.execute(select(*_COLUMNS).where(TABLE.c.run_id == run_id, TABLE.c.block == block)).first()
    return None if row is None else Block.decode(row).replay(episode, slot)


def last_episode(session: Session, run_id: int) -> int | None:
    """The highest episode with a stored replay (None: none yet)."""
    rows = session.execute(
        select(TABLE.c.block, TABLE.c.count, TABLE.c.flags)
        .where(TABLE.c.run_id == run_id)
        .order_by(TABLE.c.block.desc())
    )
    for block, count, flags in rows:
        stored = np.flatnonzero(np.frombuffer(flags, np.uint8, count=count) & STORED)
        if len(stored):
            return block * REPLAY_BLOCK + int(stored[-1])
    return None


def truncate(session: Session, run_id: int, episodes: int) -> None:
    """Forget the replay of every episode >= `episodes` (what a resumed run will produce again)."""
    keep_blocks, partial = divmod(episodes, REPLAY_BLOCK)
    session.execute(delete(TABLE).where(TABLE.c.run_id == run_id, TABLE.c.block >= keep_blocks + bool(partial)))
    if not partial:
        return
    row = session.execute(select(*_COLUMNS).where(TABLE.c.run_id == run_id, TABLE.c.block == keep_blocks)).first()
    if row is not None and row.count > partial:
        values = Block.decode(row).truncated(partial).encode()
        session.execute(update(TABLE).where(TABLE.c.run_id == run_id, TABLE.c.block == keep_blocks).values(values))
