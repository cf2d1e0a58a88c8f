"""An experiment's stored status follows its runs', and a study's all its points' runs: the one place that writes
them (the recorder, a cancel)."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import select
from sqlalchemy.orm import Session

from server.db.models import ExperimentRecord, RunRecord, StudyRecord
from server.status import TERMINAL, Status, experiment_status


def refresh_status(s: Session, exp: ExperimentRecord, now: datetime, *, study: bool = True) -> None:
    """Set `exp`'s status from its runs' as they stand in this transaction, and when it finished (once); and its
    study's, if it is a point of one (unless `study` is False: the caller refreshes the study once itself)."""
    s.flush()
    statuses = s.scalars(select(RunRecord.status).where(RunRecord.experiment_id == exp.id)).all()
    exp.status = experiment_status(exp.cancel_requested, statuses)
    exp.updated_at = now
    if exp.finished_at is None and statuses and set(statuses) <= TERMINAL:
        exp.finished_at = now
    if study and exp.study_id is not None:
        refresh_study_status(s, s.get_one(StudyRecord, exp.study_id), now)


def run_started(s: Session, exp: ExperimentRecord, now: datetime) -> None:
    """One of `exp`'s runs was claimed (it is running now): `refresh_status`, without counting the runs when the
    experiment (and its study) already runs, which a started run cannot change. The supervisor claims a run at
    every hand-over, and counting all of an experiment's (or a study's) runs was a fifth of what a claim cost."""
    study = None if exp.study_id is None else s.get_one(StudyRecord, exp.study_id)
    if exp.status != Status.running or exp.cancel_requested or (study is not None and study.status != Status.running):
        refresh_status(s, exp, now)
        return
    exp.updated_at = now
    if study is not None:
        study.updated_at = now


def refresh_study_status(s: Session, study: StudyRecord, now: datetime) -> None:
    """A study's status from all its points' runs, by the same rule as an experiment's (server/status.py)."""
    s.flush()
    statuses = s.scalars(
        select(RunRecord.status)
        .join(ExperimentRecord, ExperimentRecord.id == RunRecord.experiment_id)
        .where(ExperimentRecord.study_id == study.id)
    ).all()
    study.status = experiment_status(study.cancel_requested, statuses)
    study.updated_at = now
    if study.finished_at is None and statuses and set(statuses) <= TERMINAL:
        study.finished_at = now
