"""A study's results and comparisons from the database: each point's runs and their stored final metrics
(runs.final_metrics, written when a run finishes), through learners/analysis/study_statistics.py.

Two queries whatever the study's size (its experiments, then all their runs' finals), so the results of a
600-run study answer in milliseconds while it trains: nothing is read from the curves.
"""

from __future__ import annotations

from sqlalchemy import select
from sqlalchemy.orm import Session

from learners.analysis import study as model
from learners.analysis.study_statistics import LearnerRuns, PointRuns
from server.db.models import ExperimentRecord, RunRecord, StudyRecord
from server.services.studies import axes_of, point_experiments
from server.status import Status

DEFINITION = (
    "per run, over its last 10% of episodes (the last ceil(n / 10)): final_performance is the mean objective "
    "(equation 1), success_rate the fraction that reached the destination, collision_time_s, time_s, path_length_m "
    "and spl their means (SPL with the straight line to the goal as the shortest path); greedy_performance and "
    "greedy_success_rate are the run's last greedy evaluation. Statistics are over finished runs."
)


def point_runs(s: Session, study: StudyRecord) -> list[PointRuns]:
    """Every point with its learners' runs and the finals of the finished ones."""
    exps = point_experiments(s, study)
    values = model.point_values(axes_of(study))
    rows = s.execute(
        select(RunRecord.experiment_id, RunRecord.learner, RunRecord.status, RunRecord.final_metrics)
        .join(ExperimentRecord, ExperimentRecord.id == RunRecord.experiment_id)
        .where(ExperimentRecord.study_id == study.id)
        .order_by(RunRecord.id)
    ).all()
    by_exp: dict[int, dict[str, LearnerRuns]] = {
        e.id: {le["label"]: LearnerRuns(le["label"], le["kind"], 0) for le in e.learners} for e in exps
    }
    for exp_id, learner, status, finals in rows:
        entry = by_exp[exp_id][learner]
        entry.runs += 1
        if status == Status.done and finals:
            entry.finals.append(finals)
    return [
        PointRuns(e.study_point, values[e.study_point], list(by_exp[e.id].values()), e.id)
        for e in exps
        if e.study_point is not None
    ]


def all_labels(points: list[PointRuns]) -> list[str]:
    return list(dict.fromkeys(le.label for p in points for le in p.learners))
