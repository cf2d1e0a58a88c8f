"""Studies: storing a checked study's points as experiments (server/services/study_checks.py checks them),
reading, cancelling, deleting and estimating them. The study model itself is learners/analysis/study.py.
"""

from __future__ import annotations

import math
from collections import defaultdict

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from learners.analysis import study as model
from server.db import lifecycle
from server.db.base import utcnow
from server.db.engine import Database
from server.db.lifecycle import refresh_study_status
from server.db.models import ExperimentRecord, RunRecord, StudyRecord
from server.errors import NotFound
from server.executor.supervisor import Supervisor
from server.schemas.experiments import Progress
from server.schemas.studies import RateBasis, StudyCreate, StudyEstimate
from server.services import experiments, study_checks
from server.settings import Settings
from server.status import TERMINAL, Status

RATE_RUNS = 50  # a learner kind's episode rate is measured over its last this many finished runs


# -- storing and reading ---------------------------------------------------------------------------------------


def create(db: Database, settings: Settings, request: StudyCreate, names: list[str] | None = None) -> int:
    """Check every point, then store the study and one experiment per point in one transaction (`names`: the
    points' names, instead of the study's name and each point's values)."""
    resolved = study_checks.resolve(request)
    with db.write.begin() as s:
        experiments.check_queue(s, settings, resolved.runs, f"this study ({len(resolved.points)} points)")
        now = utcnow()
        study = StudyRecord(
            name=resolved.name,
            status=Status.queued,
            cancel_requested=False,
            base=resolved.base,
            axes=[{"path": a.path, "values": list(a.values)} for a in resolved.axes],
            points=len(resolved.points),
            created_at=now,
            updated_at=now,
        )
        s.add(study)
        exps = []
        starts = {}
        for point in resolved.points:
            name = point.name if names is None else names[point.index]
            exp = experiments.new_experiment(settings, point.prepared, name=name, with_runs=False)
            starts[point.index] = experiments.starts_of(s, point.prepared)
            exp.study = study
            exp.study_point = point.index
            exps.append(exp)
        s.add_all(exps)
        s.flush()
        # Queued in this order (run ids are the queue's order within a study): run r of every point and learner
        # before run r + 1, so the results soon have a few runs everywhere instead of every run of point 0.
        for r in range(max(e.runs_per_learner for e in exps)):
            s.add_all(
                run for e in exps if r < e.runs_per_learner for run in experiments.new_runs(e, r, starts[e.study_point])
            )
            s.flush()
        return study.id


def add_runs(db: Database, settings: Settings, study_id: int, request: StudyCreate) -> None:
    """Grow a stored study to `request`'s runs, which asks for the same study with more runs: run r is seeded by r
    alone, so the runs it has keep meaning what they mean and only the new ones train, queued run r of every
    point before run r + 1 as create does. The study and its points are queued again until the new runs end."""
    resolved = study_checks.resolve(request)
    with db.write.begin() as s:
        study = get(s, study_id)
        exps = {
            e.study_point: e for e in s.scalars(select(ExperimentRecord).where(ExperimentRecord.study_id == study_id))
        }
        grow = {p.index: p for p in resolved.points if p.prepared.request.runs > exps[p.index].runs_per_learner}
        experiments.check_queue(s, settings, sum(p.prepared.request.runs - exps[i].runs_per_learner
                                                 for i, p in grow.items()) * len(resolved.base["learners"]),
                                f"{len(grow)} points' new runs")  # fmt: skip
        starts = {i: experiments.starts_of(s, p.prepared) for i, p in grow.items()}
        now = utcnow()
        for r in range(max((p.prepared.request.runs for p in grow.values()), default=0)):
            for i, p in grow.items():
                e = exps[i]
                if e.runs_per_learner <= r < p.prepared.request.runs:
                    s.add_all(experiments.new_runs(e, r, starts[i]))
            s.flush()
        for i, p in grow.items():
            exps[i].runs_per_learner = p.prepared.request.runs
            exps[i].finished_at = None
            lifecycle.refresh_status(s, exps[i], now, study=False)
        study.base = resolved.base
        study.finished_at = None
        lifecycle.refresh_study_status(s, study, now)


def get(s: Session, study_id: int) -> StudyRecord:
    study = s.get(StudyRecord, study_id)
    if study is None:
        raise NotFound(f"no study {study_id}")
    return study


def page(s: Session, status: Status | None, limit: int, offset: int) -> tuple[list[StudyRecord], int]:
    """Newest first."""
    query = select(StudyRecord)
    count = select(func.count()).select_from(StudyRecord)
    if status is not None:
        query = query.where(StudyRecord.status == status)
        count = count.where(StudyRecord.status == status)
    items = s.scalars(query.order_by(StudyRecord.id.desc()).limit(limit).offset(offset)).all()
    return list(items), s.scalar(count) or 0


def progress(s: Session, studies: list[StudyRecord]) -> dict[int, Progress]:
    return experiments.progress_by(s, ExperimentRecord.study_id, [st.id for st in studies])


def point_experiments(s: Session, study: StudyRecord) -> list[ExperimentRecord]:
    return list(
        s.scalars(
            select(ExperimentRecord).where(ExperimentRecord.study_id == study.id).order_by(ExperimentRecord.study_point)
        )
    )


def axes_of(study: StudyRecord) -> list[model.Axis]:
    return [model.Axis(a["path"], a["values"]) for a in study.axes]


def cancel(db: Database, supervisor: Supervisor, study_id: int) -> None:
    """Every point is cancelled: queued runs at once, running ones within seconds (keeping what they made). A study
    that has already ended is left as it is (experiments.cancel says why)."""
    with db.write.begin() as s:
        study = get(s, study_id)
        if study.status in TERMINAL:
            return
        now = utcnow()
        study.cancel_requested = True
        running: list[int] = []
        for exp in point_experiments(s, study):
            running += experiments.cancel_in(s, exp, now, study=False)
        refresh_study_status(s, study, now)
    supervisor.cancel(running)


def delete(db: Database, supervisor: Supervisor, study_id: int) -> None:
    """Delete the study and every experiment it made, with all they produced; their workers are killed."""
    with db.write.begin() as s:
        study = get(s, study_id)
        run_ids = list(
            s.scalars(
                select(RunRecord.id)
                .join(ExperimentRecord, ExperimentRecord.id == RunRecord.experiment_id)
                .where(ExperimentRecord.study_id == study_id)
            )
        )
        s.delete(study)
    supervisor.forget(run_ids)


# -- estimating ------------------------------------------------------------------------------------------------


def measured_rates(s: Session, kinds: list[str]) -> dict[str, tuple[float | None, int]]:
    """One worker's episodes per second for each learner kind, over its last finished runs on this server."""
    out: dict[str, tuple[float | None, int]] = {}
    for kind in kinds:
        rows = s.execute(
            select(RunRecord.episodes_done, RunRecord.resumed_from, RunRecord.started_at, RunRecord.finished_at)
            .where(RunRecord.kind == kind, RunRecord.status == Status.done, RunRecord.started_at.is_not(None))
            .order_by(RunRecord.id.desc())
            .limit(RATE_RUNS)
        ).all()
        episodes = sum(done - resumed for done, resumed, _, _ in rows)
        seconds = sum((end - start).total_seconds() for _, _, start, end in rows if end is not None)
        out[kind] = (episodes / seconds if seconds > 0 and episodes > 0 else None, len(rows))
    return out


def estimate(s: Session, settings: Settings, request: StudyCreate) -> StudyEstimate:
    """Every check `create` makes, then the points, runs and episodes in all, and the time they would take from
    this server's measured rates."""
    resolved = study_checks.resolve(request)
    episodes_by_kind: dict[str, int] = defaultdict(int)
    runs = 0
    for point in resolved.points:
        for learner in point.prepared.learners:
            episodes_by_kind[learner["kind"]] += point.prepared.request.total_episodes() * point.prepared.request.runs
            runs += point.prepared.request.runs
    rates = measured_rates(s, list(episodes_by_kind))
    known = [r for r, _ in rates.values() if r]
    fallback = sum(known) / len(known) if known else None
    seconds = 0.0
    for kind, episodes in episodes_by_kind.items():
        rate = rates[kind][0] or fallback
        seconds = math.nan if rate is None else seconds + episodes / rate
    other = s.scalar(
        select(func.count()).select_from(RunRecord).where(RunRecord.status.in_((Status.queued, Status.running)))
    )
    if known and all(rates[k][0] for k in episodes_by_kind):
        basis = f"each learner kind's episode rate over its last {RATE_RUNS} finished runs on this server"
    elif known:
        missing = ", ".join(k for k in episodes_by_kind if not rates[k][0])
        basis = f"measured episode rates; {missing} not measured yet, so counted at the other kinds' mean rate"
    else:
        basis = "no run has finished on this server yet, so there is no episode rate to estimate from"
    return StudyEstimate(
        points=len(resolved.points),
        runs=runs,
        episodes=sum(episodes_by_kind.values()),
        workers=settings.workers,
        rates=[RateBasis(kind=k, episodes_per_s=r, runs_measured=n) for k, (r, n) in rates.items()],
        estimate_s=None if math.isnan(seconds) else seconds / settings.workers,
        other_runs=other or 0,
        basis=basis,
    )
