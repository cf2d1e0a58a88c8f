"""A stored study's finished runs written into its directory, as `evonav study` has always kept them
(learners/analysis/study_runner.py: DIR/runs/<key>.json), for its results, figures and the reproduction."""

from __future__ import annotations

from pathlib import Path

from sqlalchemy import select
from sqlalchemy.orm import Session

from learners.analysis.study_runner import StudyPlan, run_key, write_run
from server.cli.stored_outcomes import outcome
from server.db.models import ExperimentRecord, RunRecord
from server.status import Status


def write_study_runs(s: Session, study_id: int, plan: StudyPlan, runs_dir: Path) -> None:
    points = {p.index: p for p in plan.points}
    runs = s.execute(
        select(RunRecord, ExperimentRecord.study_point)
        .join(ExperimentRecord, RunRecord.experiment_id == ExperimentRecord.id)
        .where(ExperimentRecord.study_id == study_id, RunRecord.status == Status.done)
    ).all()
    for run, index in runs:
        point = points[index]
        learner = next(le for le in point.learners if le.label == run.learner)
        key = run_key(point, learner, run.run_index)
        if (runs_dir / f"{key}.json").exists():
            continue  # a finished run's record never changes: written once, as it always was
        o = outcome(s, run)
        write_run(runs_dir, key, point.spec(learner, run.run_index), o.points,
                  o.evaluations, o.network)  # fmt: skip
