"""Creating, reading, cancelling and deleting experiments (the supervisor does the running)."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from datetime import datetime
from typing import Any

from pydantic import ValidationError
from sqlalchemy import func, select, update
from sqlalchemy.orm import Session, selectinload

from learners.algorithms.network_file import Network
from learners.algorithms.registry import learner_class
from learners.analysis.experiment import run_seed
from server import limits
from server.db import write_health
from server.db.base import utcnow
from server.db.engine import Database
from server.db.lifecycle import refresh_status
from server.db.models import CheckpointRecord, ExperimentRecord, NetworkRecord, RunRecord
from server.errors import Conflict, InvalidInput, LimitExceeded, NotFound
from server.executor.supervisor import Supervisor
from server.schemas.experiments import ExperimentCreate, Progress
from server.services.scenarios import resolve_scenario
from server.services.stages import resolve_stages, start_networks
from server.settings import Settings
from server.status import TERMINAL, Status


def _learners(request: ExperimentCreate) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    learners: list[dict[str, Any]] = []
    problems: list[dict[str, Any]] = []
    seen: set[str] = set()
    for i, choice in enumerate(request.learners):
        label = choice.label or choice.kind
        if label in seen:
            problems += InvalidInput.at(
                ("body", "learners", i, "label"),
                f"label {label!r} is used twice; give each learner of an experiment its own label",
            ).problems
        seen.add(label)
        try:
            params = learner_class(choice.kind).Params.model_validate(choice.params, strict=True)
        except ValidationError as e:
            problems += InvalidInput.from_pydantic(e, ("body", "learners", i, "params")).problems
            continue
        # A warm-start network is checked here, not in the worker: a bad one is the request's fault.
        network = getattr(params, "initial_network", None)
        if network is not None:
            where = ("body", "learners", i, "params", "initial_network")
            try:
                Network.model_validate(network)
                params.warm_start()
            except ValidationError as e:
                problems += InvalidInput.from_pydantic(e, where).problems
                continue
            except ValueError as e:
                problems += InvalidInput.at(where, str(e)).problems
                continue
        learners.append({"label": label, "kind": choice.kind, "params": params.model_dump(mode="json")})
    return learners, problems


@dataclass(frozen=True)
class Prepared:
    """An experiment that passed every check, ready to store: the request with its full scenario and learners."""

    request: ExperimentCreate
    scenario: dict[str, Any]
    learners: list[dict[str, Any]]
    stages: list[dict[str, Any]] | None = None  # a staged experiment's (server/services/stages.py); None: one

    @property
    def runs(self) -> int:
        return len(self.learners) * self.request.runs


def prepare(request: ExperimentCreate) -> tuple[Prepared | None, list[dict[str, Any]]]:
    """Check a request against the presets, the learners and the episodes its stages have together (its fields,
    runs and episodes among them, were held to this server's limits as it was read): what to store, or the
    problems (each located under `body`)."""
    problems: list[dict[str, Any]] = []
    most = limits.current().episodes
    if request.stages is not None and request.total_episodes() > most:
        problems += InvalidInput.at(
            ("body", "stages"),
            f"the stages have {request.total_episodes()} episodes together; at most {most} episodes per run on "
            "this server",
            "less_than_equal",
        ).problems
    stages = None
    if request.stages is None:
        assert request.scenario is not None
        scenario, bad = resolve_scenario(request.scenario)
    else:
        stages, bad = resolve_stages(request)
        scenario = stages[-1]["scenario"]  # where the runs end up: what the experiment is compared on
    learners, bad_learners = _learners(request)
    problems += bad + bad_learners
    if problems:
        return None, problems
    return Prepared(request, scenario, learners, stages), []


def check_queue(s: Session, settings: Settings, new_runs: int, what: str = "this experiment") -> None:
    """429 when `new_runs` more would take the server's queue beyond its limit."""
    queued = s.scalar(select(func.count()).select_from(RunRecord).where(RunRecord.status == Status.queued)) or 0
    if queued + new_runs > settings.max_queued_runs:
        raise LimitExceeded(
            f"the queue is full: {queued} runs are waiting and {what} adds {new_runs}; this server "
            f"queues at most {settings.max_queued_runs}. Try again when runs have finished."
        )


def new_experiment(
    settings: Settings,
    p: Prepared,
    *,
    name: str | None = None,
    with_runs: bool = True,
    starts: dict[str, list[dict[str, Any]]] | None = None,
) -> ExperimentRecord:
    """The rows of a prepared experiment (not yet added to a session). Without `with_runs` the caller adds the
    runs (new_runs), in the order it wants them queued. `starts`: the networks its runs start from
    (stages.start_networks)."""
    request = p.request
    now = utcnow()
    last = request.stage_list()[-1]
    start = None if request.stages is None or request.stages[0].start is None else request.stages[0].start
    exp = ExperimentRecord(
        name=name or request.name,
        status=Status.queued,
        cancel_requested=False,
        scenario_request=last.scenario.model_dump(mode="json"),
        scenario=p.scenario,
        learners=p.learners,
        stages=p.stages,
        start=None if start is None else start.model_dump(mode="json", exclude_none=True),
        episodes=request.total_episodes(),
        runs_per_learner=request.runs,
        seed=request.seed,
        eval_every=request.eval_every,
        eval_starts=request.eval_starts,
        checkpoint_every=settings.checkpoint_every,
        created_at=now,
        updated_at=now,
    )
    if with_runs:
        for r in range(request.runs):
            new_runs(exp, r, starts)  # each joins exp.runs
    return exp


def new_runs(exp: ExperimentRecord, r: int, starts: dict[str, list[dict[str, Any]]] | None = None) -> list[RunRecord]:
    """Run r of every learner of `exp` (run r of every learner shares its seed), added to `exp.runs`; with
    `starts`, each run starts from its network there."""
    starts = starts or {}
    return [
        RunRecord(experiment=exp, run_index=r, learner=le["label"], kind=le["kind"], seed=run_seed(exp.seed, r),
            episodes=exp.episodes, status=Status.queued,
            initial_network=starts[le["label"]][r] if le["label"] in starts else None)
        for le in exp.learners
    ]  # fmt: skip


def starts_of(s: Session, p: Prepared) -> dict[str, list[dict[str, Any]]]:
    """The networks a prepared experiment's runs start from (none unless its first stage names a start)."""
    stages = p.request.stages
    start = None if stages is None or stages[0].start is None else stages[0].start.model_dump(mode="json")
    return start_networks(s, start, p.learners, p.request.runs)


def create(db: Database, settings: Settings, request: ExperimentCreate) -> int:
    """Validate against the presets, the learners and this server's limits; store the experiment and its runs."""
    prepared, problems = prepare(request)
    if prepared is None:
        raise InvalidInput(problems)
    with db.write.begin() as s:
        check_queue(s, settings, prepared.runs)
        starts = starts_of(s, prepared)
        # Run r of every learner before run r + 1: partial results soon cover every learner.
        exp = new_experiment(settings, prepared, starts=starts)
        s.add(exp)
        s.flush()
        return exp.id


def get(s: Session, experiment_id: int) -> ExperimentRecord:
    exp = s.get(ExperimentRecord, experiment_id)
    if exp is None:
        raise NotFound(f"no experiment {experiment_id}")
    return exp


def page(
    s: Session,
    status: Status | None,
    limit: int,
    offset: int,
    *,
    study: int | None = None,
    standalone: bool | None = None,
) -> tuple[list[ExperimentRecord], int]:
    """Newest first; only those in `status`, only the points of `study`, only those of no study (standalone) or
    of one (not standalone)."""
    query = select(ExperimentRecord).options(selectinload(ExperimentRecord.study))
    count = select(func.count()).select_from(ExperimentRecord)
    conditions = []
    if status is not None:
        conditions.append(ExperimentRecord.status == status)
    if study is not None:
        conditions.append(ExperimentRecord.study_id == study)
    if standalone is not None:
        conditions.append(ExperimentRecord.study_id.is_(None) if standalone else ExperimentRecord.study_id.is_not(None))
    if conditions:
        query = query.where(*conditions)
        count = count.where(*conditions)
    items = s.scalars(query.order_by(ExperimentRecord.id.desc()).limit(limit).offset(offset)).all()
    return list(items), s.scalar(count) or 0


def progress(s: Session, experiments: list[ExperimentRecord]) -> dict[int, Progress]:
    """Runs and episodes done of total, the current rate and an ETA, for each experiment (two queries)."""
    return progress_by(s, RunRecord.experiment_id, [e.id for e in experiments])


def progress_by(s: Session, key: Any, ids: list[int]) -> dict[int, Progress]:
    """Progress of the runs grouped by `key` (RunRecord.experiment_id; ExperimentRecord.study_id for studies)."""
    counts: dict[int, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    episodes_done: dict[int, int] = defaultdict(int)
    episodes_total: dict[int, int] = defaultdict(int)
    for group, status, n, done, total in s.execute(
        select(key, RunRecord.status, func.count(), func.sum(RunRecord.episodes_done), func.sum(RunRecord.episodes))
        .join(ExperimentRecord, ExperimentRecord.id == RunRecord.experiment_id)
        .where(key.in_(ids))
        .group_by(key, RunRecord.status)
    ):
        counts[group][status] = n
        episodes_done[group] += int(done or 0)
        episodes_total[group] += int(total or 0)
    now = utcnow()
    rate: dict[int, float] = defaultdict(float)
    for group, done, resumed, started in s.execute(
        select(key, RunRecord.episodes_done, RunRecord.resumed_from, RunRecord.started_at)
        .join(ExperimentRecord, ExperimentRecord.id == RunRecord.experiment_id)
        .where(key.in_(ids), RunRecord.status == Status.running)
    ):
        elapsed = _seconds(now, started)
        if elapsed > 0:
            rate[group] += max(0, done - resumed) / elapsed
    stall = write_health.of(s)
    out = {}
    for group in ids:
        c = counts[group]
        total = episodes_total[group]
        done = episodes_done[group]
        r = rate.get(group) or None
        out[group] = Progress(
            runs_total=sum(c.values()),
            runs_done=c[Status.done],
            runs_running=c[Status.running],
            runs_queued=c[Status.queued],
            runs_failed=c[Status.failed],
            runs_cancelled=c[Status.cancelled],
            episodes_total=total,
            episodes_done=done,
            fraction=min(1.0, done / total) if total else 0.0,
            rate_episodes_per_s=r,
            eta_s=(total - done) / r if r and c[Status.running] and stall is None else None,
            stalled=None if stall is None or not (c[Status.running] or c[Status.queued]) else _stalled(stall),
        )
    return out


def _stalled(stall: write_health.Stall) -> str:
    return f"{stall.describe()}; training is paused and carries on by itself when it can"


def _seconds(now: datetime, then: datetime | None) -> float:
    return 0.0 if then is None else (now - then).total_seconds()


def runs(s: Session, experiment_id: int) -> list[dict[str, Any]]:
    get(s, experiment_id)
    networks = dict(
        s.execute(
            select(NetworkRecord.run_id, NetworkRecord.id).where(NetworkRecord.experiment_id == experiment_id)
        ).all()
    )
    checkpoints = dict(
        s.execute(
            select(CheckpointRecord.run_id, CheckpointRecord.episode)
            .join(RunRecord, RunRecord.id == CheckpointRecord.run_id)
            .where(RunRecord.experiment_id == experiment_id)
        ).all()
    )
    rows = s.scalars(select(RunRecord).where(RunRecord.experiment_id == experiment_id).order_by(RunRecord.id)).all()
    return [
        {
            "id": r.id,
            "experiment_id": r.experiment_id,
            "index": r.run_index,
            "learner": r.learner,
            "kind": r.kind,
            "seed": r.seed,
            "status": r.status,
            "episodes": r.episodes,
            "episodes_done": r.episodes_done,
            "attempts": r.attempts,
            "deaths": r.deaths,
            "checkpoint_episode": checkpoints.get(r.id),
            "final_performance": r.final_performance,
            "network_id": networks.get(r.id),
            "error": r.error,
            "incidents": r.incidents or [],
            "worker_pid": r.worker_pid,
            "started_at": r.started_at,
            "finished_at": r.finished_at,
        }
        for r in rows
    ]


def cancel(db: Database, supervisor: Supervisor, experiment_id: int) -> None:
    """Queued runs are cancelled at once; running ones are asked to stop and keep what they produced.

    An experiment that has already ended (done, failed or cancelled) is left as it is: what a cancel asks for,
    that nothing of it runs any more, holds already, and a cancel that loses a race with the last run's end is
    no error to the user who sent it."""
    with db.write.begin() as s:
        exp = get(s, experiment_id)
        _not_a_point(exp, "cancel")
        if exp.status in TERMINAL:
            return
        running_ids = cancel_in(s, exp, utcnow())
    supervisor.cancel(running_ids)


def cancel_in(s: Session, exp: ExperimentRecord, now: datetime, *, study: bool = True) -> list[int]:
    """Mark `exp` cancelled within a write transaction: queued runs end now; returns the running runs to stop.
    (`study`: refresh its study's status too; a study's cancel does that once, after all its points.)"""
    exp.cancel_requested = True
    s.execute(
        update(RunRecord)
        .where(RunRecord.experiment_id == exp.id, RunRecord.status == Status.queued)
        .values(status=Status.cancelled, finished_at=now)
    )
    running_ids = list(
        s.scalars(select(RunRecord.id).where(RunRecord.experiment_id == exp.id, RunRecord.status == Status.running))
    )
    refresh_status(s, exp, now, study=study)
    return running_ids


def _not_a_point(exp: ExperimentRecord, action: str) -> None:
    # A study is one unit: a point cancelled or deleted alone would leave a hole in its results.
    if exp.study_id is not None:
        raise Conflict(
            f"experiment {exp.id} is point {exp.study_point} of study {exp.study_id}; {action} the study "
            f"(/api/studies/{exp.study_id}) instead: a study's points are cancelled and deleted together"
        )


def delete(db: Database, supervisor: Supervisor, experiment_id: int) -> None:
    """Delete the experiment and all it produced; its workers, if any, are killed."""
    with db.write.begin() as s:
        exp = get(s, experiment_id)
        _not_a_point(exp, "delete")
        run_ids = list(s.scalars(select(RunRecord.id).where(RunRecord.experiment_id == experiment_id)))
        s.delete(exp)
    supervisor.forget(run_ids)
