"""An experiment as the API shows it: a summary in a list, the detail with its whole configuration, and the study
it is a point of."""

from __future__ import annotations

from typing import Any

from sqlalchemy.orm import Session

from learners.analysis.study import Axis, point_at
from server.db.models import ExperimentRecord
from server.schemas.experiments import (
    ExperimentConfig,
    ExperimentDetail,
    ExperimentSummary,
    LearnerConfig,
    Progress,
    StageOut,
    StudyRef,
)
from server.services import experiments


def study_of(exp: ExperimentRecord) -> StudyRef | None:
    study = exp.study
    if study is None or exp.study_point is None:
        return None
    values = point_at([Axis(a["path"], a["values"]) for a in study.axes], exp.study_point)
    return StudyRef(id=study.id, name=study.name, point=exp.study_point, values=values)


def summary_fields(exp: ExperimentRecord, progress: Progress) -> dict[str, Any]:
    return {
        "id": exp.id,
        "name": exp.name,
        "status": exp.status,
        "preset": exp.scenario_request.get("preset", ""),
        "learners": [le["label"] for le in exp.learners],
        "episodes": exp.episodes,
        "runs": exp.runs_per_learner,
        "created_at": exp.created_at,
        "updated_at": exp.updated_at,
        "finished_at": exp.finished_at,
        "progress": progress,
        "study": study_of(exp),
    }


def summaries(s: Session, exps: list[ExperimentRecord]) -> list[ExperimentSummary]:
    progress = experiments.progress(s, exps)
    return [ExperimentSummary(**summary_fields(e, progress[e.id])) for e in exps]


def detail(s: Session, exp: ExperimentRecord) -> ExperimentDetail:
    config = ExperimentConfig(
        scenario_request=exp.scenario_request,
        scenario=exp.scenario,
        learners=[LearnerConfig(**le) for le in exp.learners],
        episodes=exp.episodes,
        runs=exp.runs_per_learner,
        seed=exp.seed,
        eval_every=exp.eval_every,
        eval_starts=exp.eval_starts,
        checkpoint_every=exp.checkpoint_every,
        stages=None if exp.stages is None else [StageOut(index=i, **st) for i, st in enumerate(exp.stages)],
        start=exp.start,
    )
    progress = experiments.progress(s, [exp])[exp.id]
    return ExperimentDetail(**summary_fields(exp, progress), config=config)


def read(s: Session, experiment_id: int) -> ExperimentDetail:
    """The experiment as GET /api/experiments/{id} shows it (404 when there is none)."""
    return detail(s, experiments.get(s, experiment_id))
