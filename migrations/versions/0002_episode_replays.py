"""Episode replays: the network (and, for policies that draw, the generator state) that drove each episode.

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-12

"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

# revision identifiers, used by Alembic.
revision: str = "0002"
down_revision: str | Sequence[str] | None = "0001"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

# Ids are 64-bit on PostgreSQL, as in 0001 (SQLite's INTEGER is 64-bit already).
ID = sa.Integer().with_variant(sa.BigInteger(), "postgresql")


def upgrade() -> None:
    op.create_table(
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


def downgrade() -> None:
    op.drop_table("episode_replays")
