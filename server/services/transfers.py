"""Transfer comparisons on the service: stored as a study of two points, the staged experiment (point 0) and the
same learners from scratch in the target world (point 1); the study's axis is `stages`, its two values the two
sides' stages. The report (learners/analysis/transfer.py) comes from the two experiments' stored curves."""

from __future__ import annotations

import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import Session

from learners.analysis.transfer import DEFAULT_THRESHOLD, Side, compare
from learners.analysis.transfer_presets import TRANSFERS
from server.db import curve_store
from server.db.engine import Database
from server.db.models import RunRecord, StudyRecord
from server.errors import Conflict, InvalidInput
from server.schemas.experiments import TransferCreate
from server.schemas.studies import StudyCreate, TransferPreset, TransferReportOut
from server.services import experiments, studies
from server.services.aggregate import matrix
from server.settings import Settings
from server.status import Status

STAGED, SCRATCH = 0, 1


def create(db: Database, settings: Settings, request: TransferCreate) -> int:
    """Check the staged experiment as POST /api/experiments does (problems where this body has them), then store
    the study of its two sides."""
    prepared, problems = experiments.prepare(request)
    if prepared is None:
        raise InvalidInput(problems)
    assert request.stages is not None
    staged = [st.model_dump(mode="json", exclude_none=True) for st in request.stages]
    target = {**staged[-1], "episodes": request.scratch_episodes or request.total_episodes()}
    target.pop("fitness", None)  # from scratch there is no old world
    base = request.model_dump(mode="json", exclude_none=True, exclude={"name", "stages", "scratch_episodes"})
    study = StudyCreate.model_validate(
        {
            "name": request.name,
            "base": {**base, "stages": [target]},
            "axes": [{"path": "stages", "values": [staged, [target]]}],
        }  # fmt: skip
    )
    names = [f"{request.name} · staged", f"{request.name} · from scratch"]
    return studies.create(db, settings, study, [n if len(n) <= 200 else n[:199] + "…" for n in names])


def is_transfer(study: StudyRecord) -> bool:
    """A study of two points over `stages`: several stages, then the last of them alone."""
    axes = study.axes
    if len(axes) != 1 or axes[0]["path"] != "stages" or len(axes[0]["values"]) != 2:
        return False
    staged, scratch = axes[0]["values"]
    # A study posted by hand may have that shape with a from-scratch side shorter than the target stage: it
    # cannot be compared at equal target episodes, so it is not one.
    return (isinstance(staged, list) and isinstance(scratch, list) and len(staged) >= 2 and len(scratch) == 1
            and staged[-1]["scenario"] == scratch[0]["scenario"]
            and scratch[0]["episodes"] >= staged[-1]["episodes"])  # fmt: skip


def presets() -> list[TransferPreset]:
    """The follow-up's transfers: a source and a target world each."""
    return [TransferPreset(name=k, description=v["description"], source=v["source"], target=v["target"])
            for k, v in TRANSFERS.items()]  # fmt: skip


def report(
    s: Session, study: StudyRecord, threshold: float = DEFAULT_THRESHOLD, points: int = 100
) -> TransferReportOut:
    """Staged against from scratch per learner; 409 for a study that is not a transfer comparison. `threshold`:
    the level to reach (learners/analysis/transfer.py), `points`: of each aligned curve."""
    if not is_transfer(study):
        raise Conflict(
            f"study {study.id} is not a transfer comparison (one axis, `stages`, with the staged stages and the "
            "target stage alone, for at least the target stage's episodes); POST /api/transfers makes one"
        )
    exps = {e.study_point: e for e in studies.point_experiments(s, study)}
    staged_exp, scratch_exp = exps[STAGED], exps[SCRATCH]
    assert staged_exp.stages is not None
    source = staged_exp.stages[-1]["first_episode"]
    learners = []
    for le in staged_exp.learners:
        staged = _side(s, staged_exp.id, le["label"], staged_exp.episodes, source)
        scratch = _side(s, scratch_exp.id, le["label"], scratch_exp.episodes, 0)
        learners.append({"learner": le["label"], "kind": le["kind"], **compare(staged, scratch, threshold, points)})
    return TransferReportOut(
        study_id=study.id,
        staged_experiment_id=staged_exp.id,
        scratch_experiment_id=scratch_exp.id,
        status=study.status,
        learners=learners,
    )


def _side(s: Session, experiment_id: int, label: str, episodes: int, source: int) -> Side:
    rows = s.execute(
        select(RunRecord.id, RunRecord.status, RunRecord.resumed_from, RunRecord.started_at, RunRecord.finished_at)
        .where(RunRecord.experiment_id == experiment_id, RunRecord.learner == label)
        .order_by(RunRecord.run_index)
    ).all()
    objective = curve_store.read_experiment(s, experiment_id, "objective")
    durations = curve_store.read_experiment(s, experiment_id, "time_s")
    obj = matrix([objective.get(r.id, np.empty(0)) for r in rows], episodes)
    dur = matrix([durations.get(r.id, np.empty(0)) for r in rows], episodes)
    wall = np.full(len(rows), np.nan)
    for i, r in enumerate(rows):
        # A run's wall time is known when one worker trained it from its first episode to its last.
        if r.status == Status.done and r.resumed_from == 0 and r.started_at and r.finished_at:
            simulated = np.nansum(dur[i])
            if simulated > 0:
                wall[i] = (r.finished_at - r.started_at).total_seconds() / simulated
    return Side(obj[:, source:], dur[:, source:], source, np.nansum(dur[:, :source], axis=1), wall)
