"""Episode replays in blocks: a row per REPLAY_BLOCK episodes of a run instead of a row per episode.

Every stored replay moves into its block (server/db/replay_store.py's format) and comes back out on downgrade,
unchanged: the same network bytes, the same generator state. The format is written out here as it was when this
migration was made, not imported from the live code: a migration must do today what it did then, whatever the
code becomes (tests/server/test_migrations.py reads what it writes with the live store).

Revision ID: 0006
Revises: 0005
Create Date: 2026-12-20

"""

import json
from collections.abc import Sequence

import numpy as np
import sqlalchemy as sa
from alembic import op

# revision identifiers, used by Alembic.
revision: str = "0006"
down_revision: str | Sequence[str] | None = "0005"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

ID = sa.Integer().with_variant(sa.BigInteger(), "postgresql")
BLOCK = 256  # replay_store's REPLAY_BLOCK when this migration was written; the format's, not a setting
STORED, HAS_NETWORK, HAS_RNG = 1, 2, 4  # a slot's flag bits
# numpy's PCG64 state in 40 bytes: the 128-bit state and increment as two little-endian 64-bit halves each, low
# half first, then has_uint32 and uinteger
RNG = np.dtype([("state", "<u8", (2,)), ("inc", "<u8", (2,)), ("has_uint32", "<u4"), ("uinteger", "<u4")])
LOW = (1 << 64) - 1


def _pack_rng(state: dict) -> tuple:
    s, inc = state["state"]["state"], state["state"]["inc"]
    return (s & LOW, s >> 64), (inc & LOW, inc >> 64), state["has_uint32"], state["uinteger"]


def _unpack_rng(record: np.void) -> dict:
    return {
        "bit_generator": "PCG64",
        "state": {
            "state": (int(record["state"][1]) << 64) | int(record["state"][0]),
            "inc": (int(record["inc"][1]) << 64) | int(record["inc"][0]),
        },
        "has_uint32": int(record["has_uint32"]),
        "uinteger": int(record["uinteger"]),
    }


def _block_row(run_id: int, block: int, slots: dict[int, tuple[bytes | None, dict | None]]) -> dict:
    """One block's row from its replays by slot: (network as float64 bytes or None, generator state or None)."""
    count = max(slots) + 1
    flags = np.zeros(count, np.uint8)
    sizes = {len(network) // 8 for network, _ in slots.values() if network is not None}
    if len(sizes) > 1:
        raise ValueError(f"run {run_id}: its networks have different sizes {sorted(sizes)}")
    networks = np.zeros((count, sizes.pop())) if sizes else None
    rngs = np.zeros(count, RNG) if any(rng is not None for _, rng in slots.values()) else None
    for slot, (network, rng) in slots.items():
        flags[slot] = STORED | (HAS_NETWORK if network is not None else 0) | (HAS_RNG if rng is not None else 0)
        if network is not None:
            networks[slot] = np.frombuffer(network, dtype="<f8")
        if rng is not None:
            rngs[slot] = _pack_rng(rng)
    return {
        "run_id": run_id,
        "block": block,
        "count": count,
        "flags": flags.tobytes(),
        "network_size": None if networks is None else networks.shape[1],
        "networks": None if networks is None else networks.astype("<f8").tobytes(),
        "rngs": None if rngs is None else rngs.tobytes(),
    }


def _replay_blocks() -> sa.Table:
    return op.create_table(
        "replay_blocks",
        sa.Column("run_id", ID, nullable=False),
        sa.Column("block", sa.Integer(), nullable=False),
        sa.Column("count", sa.Integer(), nullable=False),
        sa.Column("flags", sa.LargeBinary(), nullable=False),
        sa.Column("network_size", sa.Integer(), nullable=True),
        sa.Column("networks", sa.LargeBinary(), nullable=True),
        sa.Column("rngs", sa.LargeBinary(), nullable=True),
        sa.ForeignKeyConstraint(["run_id"], ["runs.id"], name=op.f("fk_replay_blocks_run_id_runs"), ondelete="CASCADE"),
        sa.PrimaryKeyConstraint("run_id", "block", name=op.f("pk_replay_blocks")),
    )


def _episode_replays() -> sa.Table:
    return op.create_table(
        "episode_replays",
        sa.Column("run_id", ID, nullable=False),
        sa.Column("episode", sa.Integer(), nullable=False),
        sa.Column("network", sa.LargeBinary(), nullable=True),
        sa.Column("rng", sa.JSON(), nullable=True),
        sa.ForeignKeyConstraint(
            ["run_id"], ["runs.id"], name=op.f("fk_episode_replays_run_id_runs"), ondelete="CASCADE"
        ),
        sa.PrimaryKeyConstraint("run_id", "episode", name=op.f("pk_episode_replays")),
    )


def upgrade() -> None:
    blocks = _replay_blocks()
    bind = op.get_bind()
    old = sa.table("episode_replays", sa.column("run_id"), sa.column("episode"), sa.column("network"), sa.column("rng"))
    runs = [r for (r,) in bind.execute(sa.select(old.c.run_id).distinct())]
    for run_id in runs:  # a run at a time: a run's replays are at most a few MB
        by_block: dict[int, dict[int, tuple[bytes | None, dict | None]]] = {}
        rows = bind.execute(sa.select(old.c.episode, old.c.network, old.c.rng).where(old.c.run_id == run_id))
        for episode, network, rng in rows:
            block, slot = divmod(episode, BLOCK)
            rng = json.loads(rng) if isinstance(rng, str) else rng  # SQLite hands untyped JSON back as text
            by_block.setdefault(block, {})[slot] = (network, rng)
        if by_block:
            bind.execute(sa.insert(blocks), [_block_row(run_id, b, slots) for b, slots in sorted(by_block.items())])
    op.drop_table("episode_replays")


def downgrade() -> None:
    replays = _episode_replays()
    bind = op.get_bind()
    blocks = sa.table(
        "replay_blocks",
        *(sa.column(c) for c in ("run_id", "block", "count", "flags", "network_size", "networks", "rngs")),
    )
    for row in bind.execute(sa.select(blocks)).all():
        flags = np.frombuffer(row.flags, np.uint8, count=row.count)
        networks = None if row.networks is None else np.frombuffer(row.networks, "<f8").reshape(-1, row.network_size)
        rngs = None if row.rngs is None else np.frombuffer(row.rngs, RNG, count=row.count)
        out = []
        for slot in np.flatnonzero(flags & STORED).tolist():
            flag = int(flags[slot])
            network = networks[slot].astype("<f8").tobytes() if flag & HAS_NETWORK else None
            rng = _unpack_rng(rngs[slot]) if flag & HAS_RNG else None
            out.append({"run_id": row.run_id, "episode": row.block * BLOCK + slot, "network": network, "rng": rng})
        if out:
            bind.execute(sa.insert(replays), out)
    op.drop_table("replay_blocks")
