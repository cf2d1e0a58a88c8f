"""Studies: sweeps whose points are experiments; each run's final metrics; SPL per episode.

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-15

"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

# revision identifiers, used by Alembic.
revision: str = "0003"
down_revision: str | Sequence[str] | None = "0002"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

# Ids are 64-bit on PostgreSQL, as in 0001 (SQLite's INTEGER is 64-bit already).
ID = sa.Integer().with_variant(sa.BigInteger(), "postgresql")


def upgrade() -> None:
    op.create_table(
        "studies",
        sa.Column("id", ID, nullable=False),
        sa.Column("name", sa.String(length=200), nullable=False),
        sa.Column("status", sa.String(length=16), nullable=False),
        sa.Column("cancel_requested", sa.Boolean(), nullable=False),
        sa.Column("base", sa.JSON(), nullable=False),
        sa.Column("axes", sa.JSON(), nullable=False),
        sa.Column("points", sa.Integer(), nullable=False),
        sa.Column("created_at", sa.DateTime(), nullable=False),
        sa.Column("updated_at", sa.DateTime(), nullable=False),
        sa.Column("finished_at", sa.DateTime(), nullable=True),
        sa.CheckConstraint(
            "status IN ('queued', 'running', 'done', 'failed', 'cancelled')", name=op.f("ck_studies_status")
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_studies")),
        sqlite_autoincrement=True,
    )
    with op.batch_alter_table("studies", schema=None) as batch_op:
        batch_op.create_index("ix_studies_status_id", ["status", "id"], unique=False)

    with op.batch_alter_table("experiments", schema=None) as batch_op:
        batch_op.add_column(sa.Column("study_id", ID, nullable=True))
        batch_op.add_column(sa.Column("study_point", sa.Integer(), nullable=True))
        batch_op.create_index(batch_op.f("ix_experiments_study_id"), ["study_id"], unique=False)
        batch_op.create_foreign_key(
            batch_op.f("fk_experiments_study_id_studies"), "studies", ["study_id"], ["id"], ondelete="CASCADE"
        )

    with op.batch_alter_table("runs", schema=None) as batch_op:
        batch_op.add_column(sa.Column("final_metrics", sa.JSON(), nullable=True))

    with op.batch_alter_table("curve_blocks", schema=None) as batch_op:
        batch_op.add_column(sa.Column("spl", sa.LargeBinary(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("curve_blocks", schema=None) as batch_op:
        batch_op.drop_column("spl")
    with op.batch_alter_table("runs", schema=None) as batch_op:
        batch_op.drop_column("final_metrics")
    with op.batch_alter_table("experiments", schema=None) as batch_op:
        batch_op.drop_constraint(batch_op.f("fk_experiments_study_id_studies"), type_="foreignkey")
        batch_op.drop_index(batch_op.f("ix_experiments_study_id"))
        batch_op.drop_column("study_point")
        batch_op.drop_column("study_id")
    with op.batch_alter_table("studies", schema=None) as batch_op:
        batch_op.drop_index("ix_studies_status_id")
    op.drop_table("studies")
