"""Each run's incidents: what happened to it on the way (a worker that died, a checkpoint that could not be used,
episodes that were not stored), kept after the run has finished.

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-18

"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

# revision identifiers, used by Alembic.
revision: str = "0004"
down_revision: str | Sequence[str] | None = "0003"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.add_column("runs", sa.Column("incidents", sa.JSON(), nullable=True))


def downgrade() -> None:
    if op.get_bind().dialect.name == "sqlite":  # in place (SQLite 3.35+), as 0003 does: no copy of the table
        op.execute("ALTER TABLE runs DROP COLUMN incidents")
    else:
        op.drop_column("runs", "incidents")
