"""Episode replays in blocks: a row per REPLAY_BLOCK episodes of a run instead of a row per episode.

Every stored replay moves into its block (server/db/replay_store.py's format) and comes back out on downgrade,
unchanged: the same network bytes, the same generator state.

Revision ID: 0006
Revises: 0005
Create Date: 2026-12-20

"""

import json
from collections.abc import Sequence

import numpy as np
import sqlalchemy as sa
from alembic import op
from sqlalchemy.orm import Session

from learners.events import EpisodeReplay
from server.db import replay_store

# revision identifiers, used by Alembic.
revision: str = "0006"
down_revision: str | Sequence[str] | None = "0005"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

ID = sa.Integer().with_variant(sa.BigInteger(), "postgresql")
BLOCK = 256  # replay_store's REPLAY_BLOCK when this migration was written; the format's, not a setting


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
    assert BLOCK == replay_store.REPLAY_BLOCK
    _replay_blocks()
    bind = op.get_bind()
    old = sa.table("episode_replays", sa.column("run_id"), sa.column("episode"), sa.column("network"), sa.column("rng"))
    runs = [r for (r,) in bind.execute(sa.select(old.c.run_id).distinct())]
    # The store's own write, in the migration's transaction (a Session on its connection does not commit it).
    with Session(bind=bind) as session:
        for run_id in runs:  # a run at a time: a run's replays are at most a few MB
            rows = bind.execute(sa.select(old.c.episode, old.c.network, old.c.rng).where(old.c.run_id == run_id))
            replays = [
                EpisodeReplay(
                    episode,
                    None if network is None else np.frombuffer(network, dtype="<f8").tolist(),
                    json.loads(rng) if isinstance(rng, str) else rng,  # SQLite hands untyped JSON back as text
                )
                for episode, network, rng in rows
            ]
            replay_store.write_replays(session, run_id, replays)
    op.drop_table("episode_replays")


def downgrade() -> None:
    replays = _episode_replays()
    bind = op.get_bind()
    blocks = sa.table(
        "replay_blocks",
        *(sa.column(c) for c in ("run_id", "block", "count", "flags", "network_size", "networks", "rngs")),
    )
    for row in bind.execute(sa.select(blocks)).all():
        arrays = replay_store.Block.decode(row)
        out = []
        for slot in range(row.count):
            replay = arrays.replay(row.block * BLOCK + slot, slot)
            if replay is not None:
                network = None if replay.network is None else np.asarray(replay.network, dtype="<f8").tobytes()
                out.append({"run_id": row.run_id, "episode": replay.episode, "network": network, "rng": replay.rng})
        if out:
            bind.execute(sa.insert(replays), out)
    op.drop_table("replay_blocks")
