"""The command line's runner: experiments trained by the service's own machinery into a store of the command's own.

`evonav train --out DIR` (and transfer, study, reproduce) keeps its runs in DIR/evonav.db, the SQLite file `evonav serve
--data-dir DIR` serves. It opens it as the server does (server/machinery.py: locked, migrated, runs left running
put back in the queue), creates its experiment through the service's create (server/services/experiments.py),
so what the API refuses the command line refuses, and waits while the supervisor trains it, drawing one progress
bar per learner from the episodes the recorder has stored. The same command run again on the same DIR finds its
experiment there and trains only what is missing: the supervisor resumes unfinished runs from their checkpoints,
as a restarted server does. Ctrl-C and SIGTERM stop the workers cooperatively (each checkpoints where it is).
"""

from __future__ import annotations

import contextlib
import json
import signal
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from sqlalchemy import func, select

from learners.running.worker_start import start_method
from server.db.lock import DatabaseInUse, DatabaseUnavailable
from server.db.models import ExperimentRecord, RunRecord, StudyRecord
from server.errors import InvalidInput, ServiceError
from server.limits import Limits, bound
from server.machinery import Machinery
from server.schemas.experiments import ExperimentCreate
from server.schemas.studies import StudyCreate
from server.services import experiments, studies
from server.services.study_checks import resolve
from server.settings import Settings
from server.status import TERMINAL, Status

STORE = "evonav.db"
PROGRESS_S = 0.5  # how often the bars read the stored progress


def store_settings(out: Path, workers: int) -> Settings:
    """The service's settings for a command's store in `out`: its own file whatever EVONAV_DATABASE_URL says, the
    command line's ranges (a million episodes, a thousand runs), and workers at full priority (the command is
    what the user waits for)."""
    method = start_method()  # EVONAV_WORKER_START checked here, to say what is allowed in the command's words
    out.mkdir(parents=True, exist_ok=True)
    return Settings(data_dir=out, database_url=f"sqlite:///{(out / STORE).resolve()}", workers=workers,
                    worker_nice=0, worker_start=method, max_episodes=1_000_000, max_runs=1000,
                    max_study_points=100_000)  # fmt: skip


def request_of(body: dict[str, Any], settings: Settings) -> ExperimentCreate:
    """The body as the API reads it: from JSON, under the store's limits."""
    with bound(Limits.of(settings)):
        try:
            return ExperimentCreate.model_validate_json(json.dumps(body))
        except ValueError as e:
            raise ValueError(f"bad experiment: {e}") from None


def problems_text(e: InvalidInput) -> str:
    return "; ".join(f"{'.'.join(str(part) for part in p['loc'][1:])}: {p['msg']}" for p in e.problems)


@contextlib.contextmanager
def opened(settings: Settings) -> Iterator[Machinery]:
    """The machinery on the store, started; stopped however the block ends (SIGTERM ends it as Ctrl-C does)."""
    try:
        machinery = Machinery.open(settings)
    except (DatabaseInUse, DatabaseUnavailable) as e:
        raise ValueError(str(e)) from None
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        machinery.start()
        yield machinery
    finally:
        machinery.close()
        signal.signal(signal.SIGTERM, previous)


def _interrupt(_signum: int, _frame: Any) -> None:
    raise KeyboardInterrupt


def train(machinery: Machinery, settings: Settings, request: ExperimentCreate, *, quiet: bool) -> int:
    """Train `request`'s experiment in the store (the one already there, resumed, or a new one) to its end; its id.
    A run that failed is an error naming it."""
    with bound(Limits.of(settings)):
        prepared, problems = experiments.prepare(request)
        if prepared is None:
            raise ValueError(problems_text(InvalidInput(problems)))
        with machinery.db.read() as s:
            exp_id = same_experiment(s, prepared)
        if exp_id is None:
            with in_command_words():
                exp_id = experiments.create(machinery.db, settings, request)
    machinery.supervisor.wake()
    status = follow(machinery, exp_id, quiet=quiet)
    if status != Status.done:
        raise ValueError(failure(machinery, exp_id, status))
    return exp_id


def same_experiment(s: Any, p: experiments.Prepared) -> int | None:
    """The store's experiment of this request, unless it failed (then the command trains it anew)."""
    r = p.request
    found = s.scalars(
        select(ExperimentRecord)
        .where(ExperimentRecord.study_id.is_(None), ExperimentRecord.status != Status.failed,
               ExperimentRecord.cancel_requested.is_(False), ExperimentRecord.seed == r.seed,
               ExperimentRecord.episodes == r.total_episodes(), ExperimentRecord.runs_per_learner == r.runs)
        .order_by(ExperimentRecord.id.desc())
    ).all()  # fmt: skip
    for exp in found:
        if (exp.scenario, exp.learners, exp.stages, exp.eval_every, exp.eval_starts) == (
            p.scenario, p.learners, p.stages, r.eval_every, r.eval_starts
        ):  # fmt: skip
            return exp.id
    return None


@contextlib.contextmanager
def in_command_words() -> Iterator[None]:
    """A service's refusal as the command line reports it: a ValueError with each problem, or the service's detail."""
    try:
        yield
    except InvalidInput as e:
        raise ValueError(problems_text(e)) from None
    except ServiceError as e:
        raise ValueError(e.detail) from None


def _but_runs(base: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in base.items() if k != "runs"}


def stored_study(s: Any, settings: Settings, request: StudyCreate) -> StudyRecord | None:
    """The store's study of this request, unless it failed or was cancelled. The same study but for its runs is
    this one: run r is seeded by r alone, so more runs add to those it has and fewer read its first ones (the
    outputs take the plan's runs)."""
    with bound(Limits.of(settings)):
        resolved = resolve(request)
    axes = [{"path": a.path, "values": list(a.values)} for a in resolved.axes]
    found = s.scalars(
        select(StudyRecord)
        .where(StudyRecord.name == resolved.name, StudyRecord.status != Status.failed,
               StudyRecord.cancel_requested.is_(False))
        .order_by(StudyRecord.id.desc())
    ).all()  # fmt: skip
    return next((st for st in found if (_but_runs(st.base), st.axes) == (_but_runs(resolved.base), axes)), None)


def train_study(machinery: Machinery, settings: Settings, request: StudyCreate, *, quiet: bool) -> int:
    """Train `request`'s study in the store (the one already there, resumed, or a new one) to its end; its id."""
    with bound(Limits.of(settings)):
        resolved = resolve(request)
        with machinery.db.read() as s:
            same = stored_study(s, settings, request)
            study_id = None if same is None else same.id
            grows = same is not None and same.base.get("runs", 0) < resolved.base.get("runs", 0)
        if grows:
            with in_command_words():
                studies.add_runs(machinery.db, settings, study_id, request)
        if study_id is None:
            with in_command_words():
                study_id = studies.create(machinery.db, settings, request)
    machinery.supervisor.wake()
    with machinery.db.read() as s:
        exp_ids = s.scalars(select(ExperimentRecord.id).where(ExperimentRecord.study_id == study_id)).all()
        total = s.scalar(select(func.sum(RunRecord.episodes)).where(RunRecord.experiment_id.in_(exp_ids))) or 0
    from tqdm import tqdm

    stored = select(func.sum(RunRecord.episodes_done)).where(RunRecord.experiment_id.in_(exp_ids))
    with tqdm(total=total, unit="ep", desc=resolved.name[:30], disable=quiet) as bar:
        while True:
            with machinery.db.read() as s:
                status = s.scalar(select(StudyRecord.status).where(StudyRecord.id == study_id))
                bar.n = int(s.scalar(stored) or 0)
            bar.refresh()
            if status in TERMINAL:
                break
            if not machinery.supervisor.alive:
                raise ValueError(machinery.supervisor.fatal or "the supervisor stopped")
            time.sleep(PROGRESS_S)
    if status != Status.done:
        for exp_id in exp_ids:
            with machinery.db.read() as s:
                failed = s.scalar(select(ExperimentRecord.status).where(ExperimentRecord.id == exp_id))
            if failed != Status.done:
                raise ValueError(failure(machinery, exp_id, failed))
    return study_id


def follow(machinery: Machinery, exp_id: int, *, quiet: bool) -> str:
    """Draw each learner's stored episodes until the experiment has ended; its status."""
    from tqdm import tqdm

    with machinery.db.read() as s:
        exp = s.get_one(ExperimentRecord, exp_id)
        totals = {le["label"]: exp.episodes * exp.runs_per_learner for le in exp.learners}
    bars = {label: tqdm(total=total, desc=f"{label:>16}", unit="ep", position=i, disable=quiet)
            for i, (label, total) in enumerate(totals.items())}  # fmt: skip
    stored_episodes = select(RunRecord.learner, func.sum(RunRecord.episodes_done)).group_by(RunRecord.learner)
    try:
        while True:
            with machinery.db.read() as s:
                status = s.scalar(select(ExperimentRecord.status).where(ExperimentRecord.id == exp_id))
                done = dict(s.execute(stored_episodes.where(RunRecord.experiment_id == exp_id)).all())
            for label, bar in bars.items():
                bar.n = int(done.get(label) or 0)  # a resumed run goes back to its checkpoint
                bar.refresh()
            if status in TERMINAL:
                return status
            if not machinery.supervisor.alive:
                raise ValueError(machinery.supervisor.fatal or "the supervisor stopped")
            time.sleep(PROGRESS_S)
    finally:
        for bar in bars.values():
            bar.close()


def failure(machinery: Machinery, exp_id: int, status: str) -> str:
    with machinery.db.read() as s:
        bad = s.execute(select(RunRecord.learner, RunRecord.run_index, RunRecord.error)
                        .where(RunRecord.experiment_id == exp_id, RunRecord.status == Status.failed)
                        .order_by(RunRecord.id)).first()  # fmt: skip
    if bad is None:
        return f"experiment {exp_id} ended {status}"
    learner, run, error = bad
    return f"{learner} run {run} failed: {(error or '').strip()}"
