"""A stored experiment's runs as the command line's outcomes (learners/analysis/experiment.py), for its files.

Read back from the store, a run is what its worker reported: every episode's point (the curve store keeps the
float64 each was sent as), its greedy evaluations and its converged network. So curves.csv, summary.json and the
networks written from here are the files `evonav train` has always written for the same seed.
"""

from __future__ import annotations

from sqlalchemy import select
from sqlalchemy.orm import Session

from learners.analysis.experiment import RunOutcome
from learners.running.curve_arrays import POINT_FIELDS
from learners.running.events import ConvergedNetwork, EpisodePoint, EvaluationPoint
from server.db import curve_store
from server.db.models import EvaluationRecord, NetworkRecord, RunRecord

METRICS = POINT_FIELDS[1:]


def stored_outcomes(s: Session, experiment_id: int) -> list[RunOutcome]:
    """Its runs in the order they were queued: run r of every learner, then run r + 1."""
    runs = s.scalars(select(RunRecord).where(RunRecord.experiment_id == experiment_id).order_by(RunRecord.id)).all()
    return [outcome(s, run) for run in runs]


def outcome(s: Session, run: RunRecord) -> RunOutcome:
    curves = curve_store.read_run_metrics(s, run.id, METRICS)
    columns = [curves[m][: run.episodes].tolist() for m in METRICS]
    reached = METRICS.index("reached")
    points = [
        EpisodePoint(episode, *(bool(v) if i == reached else v for i, v in enumerate(values)))
        for episode, values in enumerate(zip(*columns, strict=True))
    ]
    evaluations = [
        EvaluationPoint(e.episode, e.objective_mean, e.objective_std, e.reached_fraction)
        for e in s.scalars(
            select(EvaluationRecord).where(EvaluationRecord.run_id == run.id).order_by(EvaluationRecord.episode)
        )
    ]
    net = s.scalar(select(NetworkRecord).where(NetworkRecord.run_id == run.id))
    wall_s = None
    if run.started_at is not None and run.finished_at is not None:
        wall_s = (run.finished_at - run.started_at).total_seconds()  # its last attempt's
    return RunOutcome(
        learner=run.learner,
        run=run.run_index,
        seed=run.seed,
        points=points,
        evaluations=evaluations,
        network=None if net is None else ConvergedNetwork(net.architecture, net.params),
        wall_s=wall_s,
    )
