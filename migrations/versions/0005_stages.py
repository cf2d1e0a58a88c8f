"""Staged experiments: an experiment's stages (each a world and its episodes) and the stored networks its first
stage starts from; each run's own starting network (an experiment's run r starts from another's run r).

Revision ID: 0005
Revises: 0004
Create Date: 2026-12-19

"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

# revision identifiers, used by Alembic.
revision: str = "0005"
down_revision: str | Sequence[str] | None = "0004"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

COLUMNS = (("experiments", "stages"), ("experiments", "start"), ("runs", "initial_network"))


def upgrade() -> None:
    # Nullable, no default: every experiment stored before is one of one scenario, as NULL says.
    for table, column in COLUMNS:
        op.add_column(table, sa.Column(column, sa.JSON(), nullable=True))


def downgrade() -> None:
    for table, column in reversed(COLUMNS):
        if op.get_bind().dialect.name == "sqlite":  # in place (SQLite 3.35+), as 0004 does: no copy of the table
            op.execute(f"ALTER TABLE {table} DROP COLUMN {column}")
        else:
            op.drop_column(table, column)
