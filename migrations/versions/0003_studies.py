"""Studies: sweeps whose points are experiments; each run's final metrics; SPL per episode.

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-15

"""

from collections.abc import Iterator, Sequence
from contextlib import contextmanager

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

    # The foreign key of experiments.study_id needs SQLite's copy and move (batch mode); the copy keeps
    # AUTOINCREMENT and the sequence, or the ids of deleted experiments would come back. The other columns are
    # added in place.
    with (
        _keeping_sequence("experiments"),
        op.batch_alter_table("experiments", table_kwargs={"sqlite_autoincrement": True}) as batch_op,
    ):
        batch_op.add_column(sa.Column("study_id", ID, nullable=True))
        batch_op.add_column(sa.Column("study_point", sa.Integer(), nullable=True))
        batch_op.create_index(batch_op.f("ix_experiments_study_id"), ["study_id"], unique=False)
        batch_op.create_foreign_key(
            batch_op.f("fk_experiments_study_id_studies"), "studies", ["study_id"], ["id"], ondelete="CASCADE"
        )
    op.add_column("runs", sa.Column("final_metrics", sa.JSON(), nullable=True))
    op.add_column("curve_blocks", sa.Column("spl", sa.LargeBinary(), nullable=True))


@contextmanager
def _keeping_sequence(table: str) -> Iterator[None]:
    """SQLite: the table's AUTOINCREMENT sequence as it was before a copy and move (which resets it to the
    highest id copied, handing a deleted row's id out again)."""
    bind = op.get_bind()
    if bind.dialect.name != "sqlite":
        yield
        return
    seq = bind.exec_driver_sql(f"SELECT seq FROM sqlite_sequence WHERE name = '{table}'").scalar()
    yield
    if seq is not None:
        op.execute(f"UPDATE sqlite_sequence SET seq = max(seq, {int(seq)}) WHERE name = '{table}'")


def downgrade() -> None:
    if op.get_bind().dialect.name == "sqlite":  # in place (SQLite 3.35+): no copy, the sequences untouched
        op.execute("ALTER TABLE curve_blocks DROP COLUMN spl")
        op.execute("ALTER TABLE runs DROP COLUMN final_metrics")
    else:
        op.drop_column("curve_blocks", "spl")
        op.drop_column("runs", "final_metrics")
    with (
        _keeping_sequence("experiments"),
        op.batch_alter_table("experiments", table_kwargs={"sqlite_autoincrement": True}) as batch_op,
    ):
        batch_op.drop_constraint(batch_op.f("fk_experiments_study_id_studies"), type_="foreignkey")
        batch_op.drop_index(batch_op.f("ix_experiments_study_id"))
        batch_op.drop_column("study_point")
        batch_op.drop_column("study_id")
    with op.batch_alter_table("studies", schema=None) as batch_op:
        batch_op.drop_index("ix_studies_status_id")
    op.drop_table("studies")
