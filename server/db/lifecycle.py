"""An experiment's stored status follows its runs': the one place that writes it (the recorder, a cancel)."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import select
from sqlalchemy.orm import Session

from server.db.models import ExperimentRecord, RunRecord
from server.status import TERMINAL, experiment_status


def refresh_status(s: Session, exp: ExperimentRecord, now: datetime) -> None:
    """Set `exp`'s status from its runs' as they stand in this transaction, and when it finished (once)."""
    s.flush()
    statuses = s.scalars(select(RunRecord.status).where(RunRecord.experiment_id == exp.id)).all()
    exp.status = experiment_status(exp.cancel_requested, statuses)
    exp.updated_at = now
    if exp.finished_at is None and statuses and set(statuses) <= TERMINAL:
        exp.finished_at = now
