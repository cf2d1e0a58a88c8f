"""What the supervisor writes: claiming runs, recording worker events, and recovering after a restart.

Every method is one write transaction. Only the supervisor thread calls these, so the event stream of a run is
applied in order; the API's own writes (create, cancel, delete) interleave safely because each claim and each
event is checked against the run's current row (a run that was cancelled or deleted meanwhile is left alone).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from datetime import datetime
from typing import Any

import numpy as np
from sqlalchemy import delete, select, update
from sqlalchemy.orm import Session

from learners.metrics import final_performance
from learners.version import evonav_version
from server.db import curve_store
from server.db.base import utcnow
from server.db.engine import Database
from server.db.models import (
    CheckpointRecord,
    EpisodeReplayRecord,
    EvaluationRecord,
    ExperimentRecord,
    NetworkRecord,
    RunRecord,
)
from server.executor.local import ExecutorEvent
from server.executor.specs import learner_params, run_spec
from server.status import TERMINAL, Status, experiment_status


@dataclass(frozen=True)
class Assignment:
    run_id: int
    spec_json: str
    checkpoint: dict[str, Any] | None
    start_episode: int


# Why a worker stopped without finishing, as the supervisor asked it to.
CANCEL = "cancel"  # the user cancelled: the run ends, keeping what it produced
SHUTDOWN = "shutdown"  # the server is stopping: the run waits, and resumes at the next start


class Recorder:
    def __init__(self, db: Database, *, retry_limit: int) -> None:
        self.db = db
        self.retry_limit = retry_limit

    # -- scheduling -----------------------------------------------------------------------------------------

    def queued(self, limit: int) -> list[int]:
        """The next runs to start, oldest first (run r of every learner before run r + 1)."""
        with self.db.read() as s:
            return list(
                s.scalars(
                    select(RunRecord.id).where(RunRecord.status == Status.queued).order_by(RunRecord.id).limit(limit)
                )
            )

    def claim(self, run_id: int) -> Assignment | None:
        """Mark a queued run running and build its assignment, resuming from its checkpoint (None if gone)."""
        with self.db.write.begin() as s:
            now = utcnow()
            claimed = s.execute(
                update(RunRecord)
                .where(RunRecord.id == run_id, RunRecord.status == Status.queued)
                .values(status=Status.running)
            ).rowcount
            if not claimed:
                return None  # cancelled or deleted meanwhile
            run = s.get_one(RunRecord, run_id)
            exp = run.experiment
            checkpoint = s.get(CheckpointRecord, run_id)
            start = 0 if checkpoint is None else checkpoint.episode
            # Whatever the last attempt produced after its checkpoint is produced again, identically: drop it,
            # so that each episode has exactly one point.
            curve_store.truncate(s, run_id, start)
            s.execute(
                delete(EpisodeReplayRecord).where(
                    EpisodeReplayRecord.run_id == run_id, EpisodeReplayRecord.episode >= start
                )
            )
            s.execute(
                delete(EvaluationRecord).where(EvaluationRecord.run_id == run_id, EvaluationRecord.episode > start)
            )
            s.execute(delete(NetworkRecord).where(NetworkRecord.run_id == run_id))
            run.attempts += 1
            run.episodes_done = start
            run.resumed_from = start
            run.started_at = now
            run.worker_pid = None
            self._touch(s, exp, now)
            spec = run_spec(exp, run)
            return Assignment(run_id, spec.model_dump_json(), None if checkpoint is None else checkpoint.state, start)

    def unclaim(self, run_id: int) -> None:
        """A claimed run whose worker could not be started goes back to the queue."""
        with self.db.write.begin() as s:
            s.execute(
                update(RunRecord)
                .where(RunRecord.id == run_id, RunRecord.status == Status.running)
                .values(status=Status.queued)
            )

    def recover(self) -> int:
        """At start: runs left running by a stopped or crashed server wait again (their checkpoints are kept)."""
        with self.db.write.begin() as s:
            runs = s.scalars(select(RunRecord).where(RunRecord.status == Status.running)).all()
            now = utcnow()
            for run in runs:
                run.status = Status.cancelled if run.experiment.cancel_requested else Status.queued
                run.worker_pid = None
                if run.status == Status.cancelled:
                    run.finished_at = now
            for exp in {run.experiment for run in runs}:
                self._touch(s, exp, now)
            return len(runs)

    # -- events ---------------------------------------------------------------------------------------------

    def apply(self, events: Iterable[ExecutorEvent], stop_reasons: dict[int, str]) -> None:
        """Record a batch of events in one transaction; events of runs no longer running are dropped.

        Consecutive curve points of a run are written together (one rewrite of a block, not one per event),
        and always before that run's next other event: a checkpoint or the end must find its points stored.
        """
        events = list(events)
        with self.db.write.begin() as s:
            now = utcnow()
            ids = {run_id for run_id, _ in events}
            runs = {r.id: r for r in s.scalars(select(RunRecord).where(RunRecord.id.in_(ids)))}
            points: dict[int, list[dict[str, Any]]] = {}
            replays: dict[int, list[dict[str, Any]]] = {}
            changed: set[ExperimentRecord] = set()

            def write_points(run: RunRecord) -> None:
                if points.get(run.id):
                    end = curve_store.write_points(s, run.id, points.pop(run.id))
                    run.episodes_done = max(run.episodes_done, end)
                if replays.get(run.id):
                    _write_replays(s, run.id, replays.pop(run.id))

            for run_id, event in events:
                run = runs.get(run_id)
                if run is None or run.status != Status.running:
                    continue  # deleted, or cancelled while queued: nothing of it is kept
                if event.get("type") == "curve":
                    points.setdefault(run_id, []).extend(event["points"])
                    replays.setdefault(run_id, []).extend(event.get("replays", ()))
                    continue
                write_points(run)
                self._apply_one(s, run, event, stop_reasons.get(run_id), now)
                if run.status != Status.running:
                    changed.add(run.experiment)
            for run in runs.values():
                write_points(run)
            for exp in changed:
                self._touch(s, exp, now)

    def _apply_one(
        self, s: Session, run: RunRecord, event: dict[str, Any], stop_reason: str | None, now: datetime
    ) -> None:
        kind = event.get("type")
        if kind == "started":
            run.worker_pid = int(event["pid"])
        elif kind == "evaluation":
            values = {k: float(event[k]) for k in ("objective_mean", "objective_std", "reached_fraction")}
            point = s.get(EvaluationRecord, (run.id, int(event["episode"])))
            if point is None:
                s.add(EvaluationRecord(run_id=run.id, episode=int(event["episode"]), **values))
            else:
                for k, v in values.items():
                    setattr(point, k, v)
        elif kind == "checkpoint":
            s.merge(
                CheckpointRecord(run_id=run.id, episode=int(event["episode"]), state=event["state"], created_at=now)
            )
        elif kind == "done":
            self._finish(s, run, event, now)
        elif kind == "failed":
            self._end(run, Status.failed, now, error=str(event.get("error", "failed")))
        elif kind == "stopped":
            self._stopped(run, stop_reason, now)
        elif kind == "exited" and not event.get("finished"):
            self._died(run, stop_reason, str(event.get("reason", "unknown")), now)

    def _finish(self, s: Session, run: RunRecord, event: dict[str, Any], now: datetime) -> None:
        run.episodes_done = int(event.get("episodes", run.episodes))
        run.final_performance = final_performance(curve_store.read_run(s, run.id))
        network = event.get("network")
        if network is not None:
            exp = run.experiment
            s.add(
                NetworkRecord(
                    run_id=run.id,
                    experiment_id=exp.id,
                    learner=run.learner,
                    kind=run.kind,
                    architecture=network["architecture"],
                    params=network["params"],
                    provenance={
                        "scenario": exp.scenario.get("name"),
                        "platform": exp.scenario.get("platform"),
                        "learner": run.kind,
                        "learner_params": learner_params(exp, run.learner),
                        "seed": run.seed,
                        "episodes": run.episodes,
                        "evonav_version": evonav_version(),
                        "created_at": now.isoformat(),
                        "experiment_id": exp.id,
                        "experiment_name": exp.name,
                        "run_id": run.id,
                        "run_index": run.run_index,
                        "label": run.learner,
                    },
                    created_at=now,
                )
            )
        self._end(run, Status.done, now, error=None)

    def _stopped(self, run: RunRecord, stop_reason: str | None, now: datetime) -> None:
        if stop_reason == CANCEL or run.experiment.cancel_requested:
            self._end(run, Status.cancelled, now, error=run.error)
        else:
            run.status = Status.queued  # shutting down: resume at the next start
            run.worker_pid = None

    def _died(self, run: RunRecord, stop_reason: str | None, reason: str, now: datetime) -> None:
        if stop_reason is not None or run.experiment.cancel_requested:
            self._stopped(run, stop_reason, now)  # killed after a stop request: the kill was ours
            return
        run.deaths += 1
        if run.deaths > self.retry_limit:
            self._end(
                run,
                Status.failed,
                now,
                error=f"the worker died {run.deaths} times (last: {reason}); retry limit {self.retry_limit} reached",
            )
        else:
            run.status = Status.queued
            run.worker_pid = None
            run.error = f"the worker died ({reason}); resuming from the last checkpoint"

    @staticmethod
    def _end(run: RunRecord, status: Status, now: datetime, *, error: str | None) -> None:
        run.status = status
        run.finished_at = now
        run.worker_pid = None
        run.error = error

    @staticmethod
    def _touch(s: Session, exp: ExperimentRecord, now: datetime) -> None:
        s.flush()
        statuses = s.scalars(select(RunRecord.status).where(RunRecord.experiment_id == exp.id)).all()
        status = experiment_status(exp.cancel_requested, statuses)
        exp.status = status
        exp.updated_at = now
        if exp.finished_at is None and statuses and set(statuses) <= TERMINAL:
            exp.finished_at = now


def _write_replays(s: Session, run_id: int, replays: list[dict[str, Any]]) -> None:
    # An episode sent again (a resumed run) replaces its row: one replay per (run, episode), like curve points.
    episodes = [int(r["episode"]) for r in replays]
    s.execute(
        delete(EpisodeReplayRecord).where(
            EpisodeReplayRecord.run_id == run_id, EpisodeReplayRecord.episode.in_(episodes)
        )
    )
    s.add_all(
        EpisodeReplayRecord(
            run_id=run_id,
            episode=int(r["episode"]),
            network=None if r["network"] is None else np.asarray(r["network"], dtype="<f8").tobytes(),
            rng=r["rng"],
        )
        for r in replays
    )
