"""A study as the API shows it: a summary in a list, and the detail with every point's values, experiment, status
and progress (a transfer comparison is shown the same way)."""

from __future__ import annotations

from typing import Any

from sqlalchemy.orm import Session

from learners.analysis import study as model
from server.db.models import StudyRecord
from server.schemas.experiments import Progress
from server.schemas.studies import StudyDetail, StudySummary
from server.services import experiments, studies


def summary_fields(study: StudyRecord, progress: Progress) -> dict[str, Any]:
    base = study.base
    return {
        "id": study.id,
        "name": study.name,
        "status": study.status,
        "axes": study.axes,
        "point_count": study.points,
        "learners": [model.learner_label(c) for c in base.get("learners", [])],
        "preset": (base.get("scenario") or (base.get("stages") or [{}])[-1].get("scenario") or {}).get("preset", ""),
        "created_at": study.created_at,
        "updated_at": study.updated_at,
        "finished_at": study.finished_at,
        "progress": progress,
    }


def summaries(s: Session, items: list[StudyRecord]) -> list[StudySummary]:
    progress = studies.progress(s, items)
    return [StudySummary(**summary_fields(st, progress[st.id])) for st in items]


def detail(s: Session, study: StudyRecord) -> StudyDetail:
    exps = studies.point_experiments(s, study)
    values = model.point_values(studies.axes_of(study))
    per_point = experiments.progress(s, exps)
    points = [
        {
            "index": e.study_point,
            "values": values[e.study_point],
            "experiment_id": e.id,
            "name": e.name,
            "status": e.status,
            "progress": per_point[e.id],
        }
        for e in exps
    ]
    progress = studies.progress(s, [study])[study.id]
    return StudyDetail(**summary_fields(study, progress), base=study.base, points=points)


def read(s: Session, study_id: int) -> StudyDetail:
    """The study as GET /api/studies/{id} shows it (404 when there is none)."""
    return detail(s, studies.get(s, study_id))
