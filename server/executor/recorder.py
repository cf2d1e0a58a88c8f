"""What the supervisor writes: claiming runs, recording worker events, and recovering after a restart.

Every method is one write transaction. Only the supervisor thread calls these, so the event stream of a run is
applied in order; the API's own writes (create, cancel, delete) interleave safely because each claim and each
event is checked against the run's current row (a run that was cancelled or deleted meanwhile is left alone).

What happens to a run on the way is kept on it as its `incidents` (the API's runs show them, also after the run
has finished): a worker that died, a checkpoint that could not be used (server/executor/checkpoints.py: the run
starts over), and a run that said it was done while some of its episodes were not stored (it is not done: it
goes back to the queue, like a run whose worker died, under the same retry limit, so nothing loops).
"""

from __future__ import annotations

import heapq
from collections.abc import Collection, Iterable
from dataclasses import dataclass
from datetime import datetime
from typing import Any

import numpy as np
from sqlalchemy import Text, case, cast, delete, func, select, update
from sqlalchemy.orm import Session

from learners.analysis.finals import EPISODE_FINALS, final_metrics
from learners.running.curve_arrays import CurveArrays
from learners.running.provenance import run_provenance
from learners.running.training import RunSpec
from server.db import curve_store, replay_store
from server.db.base import utcnow
from server.db.engine import Database
from server.db.lifecycle import refresh_status, run_started
from server.db.models import (
    CheckpointRecord,
    EvaluationRecord,
    ExperimentRecord,
    NetworkRecord,
    RunRecord,
)
from server.executor import checkpoints
from server.executor.events import (
    Checkpoint,
    CurvePoints,
    Done,
    EvaluationPoint,
    ExecutorEvent,
    Exited,
    Failed,
    RunEvent,
    Started,
    Stopped,
)
from server.executor.progress import RunProgress, write
from server.executor.specs import run_spec
from server.status import Status


@dataclass(frozen=True)
class Assignment:
    run_id: int
    spec: RunSpec
    checkpoint: dict[str, Any] | None
    start_episode: int


PROGRESS = (CurveArrays, CurvePoints, EvaluationPoint, Checkpoint)

# Why a worker stopped without finishing, as the supervisor asked it to.
CANCEL = "cancel"  # the user cancelled: the run ends, keeping what it produced
SHUTDOWN = "shutdown"  # the server is stopping: the run waits, and resumes at the next start


class Recorder:
    def __init__(self, db: Database, *, retry_limit: int) -> None:
        self.db = db
        self.retry_limit = retry_limit

    # -- scheduling -----------------------------------------------------------------------------------------

    def queued(self, limit: int, ending: Collection[int] = ()) -> list[int]:
        """The next `limit` runs to start, shared fairly between the work waiting (`ending`: runs still marked
        running whose end is not written yet, not counted as running).

        Work is owned by a study (all its points together) or by an experiment of its own. Each next run goes to
        the owner with the fewest runs running (counting those picked here), ties to the owner served least
        recently (whose latest run started longest ago; one that never started a run first), then to the oldest;
        within an owner, oldest first (run r of every point and learner before run r + 1). So a small experiment
        posted behind a 600-run study starts as soon as a worker is free, and from then on the two take turns,
        instead of the experiment waiting for the whole study.
        """
        with self.db.read() as s:
            owner = case(
                (ExperimentRecord.study_id.is_not(None), -ExperimentRecord.study_id), else_=RunRecord.experiment_id
            )
            rank = func.row_number().over(partition_by=owner, order_by=RunRecord.id)
            waiting = (
                select(RunRecord.id.label("id"), owner.label("owner"), rank.label("rank"))
                .join(ExperimentRecord, ExperimentRecord.id == RunRecord.experiment_id)
                .where(RunRecord.status == Status.queued)
                .subquery()
            )
            rows = s.execute(
                select(waiting.c.owner, waiting.c.id).where(waiting.c.rank <= limit).order_by(waiting.c.id)
            ).all()
            lines: dict[int, list[int]] = {}
            for key, run_id in rows:
                lines.setdefault(key, []).append(run_id)
            if not lines:
                return []
            served = {
                key: (running, last)
                for key, running, last in s.execute(
                    select(
                        owner,
                        func.count(RunRecord.id).filter(
                            RunRecord.status == Status.running, RunRecord.id.not_in(list(ending))
                        ),
                        func.max(RunRecord.started_at),
                    )
                    .select_from(RunRecord)
                    .join(ExperimentRecord, ExperimentRecord.id == RunRecord.experiment_id)
                    .where(owner.in_(list(lines)))
                    .group_by(owner)
                )
            }
        # (runs running, when last served, oldest queued run, owner): the smallest goes next. "When" is
        # (0, never), (1, the latest start in the database) or (2, the order of the picks made here).
        heap = []
        for key, ids in lines.items():
            running, last = served.get(key, (0, None))
            heap.append((running, (0, 0.0) if last is None else (1, last.timestamp()), ids[0], key))
        heapq.heapify(heap)
        picked: list[int] = []
        taken: dict[int, int] = {}
        while heap and len(picked) < limit:
            busy, _, _, key = heapq.heappop(heap)
            i = taken.get(key, 0)
            picked.append(lines[key][i])
            taken[key] = i + 1
            if i + 1 < len(lines[key]):
                heapq.heappush(heap, (busy + 1, (2, float(len(picked))), lines[key][i + 1], key))
        return picked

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
            spec = run_spec(exp, run)
            state, start = None, 0
            if run.attempts:  # a run never claimed before has stored nothing: no checkpoint, nothing to drop
                state = self._usable_checkpoint(s, run, spec, now)
                start = 0 if state is None else int(state["episode"])
                # Whatever the last attempt produced after its checkpoint is produced again, identically: drop
                # it, so that each episode has exactly one point.
                curve_store.truncate(s, run_id, start)
                replay_store.truncate(s, run_id, start)
                s.execute(
                    delete(EvaluationRecord).where(EvaluationRecord.run_id == run_id, EvaluationRecord.episode > start)
                )
                s.execute(delete(NetworkRecord).where(NetworkRecord.run_id == run_id))
            run.attempts += 1
            run.episodes_done = start
            run.resumed_from = start
            run.started_at = now
            run.worker_pid = None
            run_started(s, exp, now)
            return Assignment(run_id, spec, state, start)

    @staticmethod
    def _usable_checkpoint(s: Session, run: RunRecord, spec: RunSpec, now: datetime) -> dict[str, Any] | None:
        """The run's checkpoint if it can resume the run; a bad one is noted on the run, deleted, and None."""
        # Read as text: a row cut short is not JSON, and the column's own decoding would raise at the fetch.
        raw = cast(CheckpointRecord.state, Text)
        row = s.execute(select(CheckpointRecord.episode, raw).where(CheckpointRecord.run_id == run.id)).first()
        if row is None:
            return None
        state, why = checkpoints.check(spec, row[1])
        if why is None:
            return state
        s.execute(delete(CheckpointRecord).where(CheckpointRecord.run_id == run.id))
        note(run, now, row[0], f"its checkpoint at episode {row[0]} could not be used: {why}; started over from 0")
        return None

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
                refresh_status(s, exp, now)
            return len(runs)

    # -- events ---------------------------------------------------------------------------------------------

    def apply(self, events: Iterable[ExecutorEvent], stop_reasons: dict[int, str]) -> None:
        """Record a batch of events in one transaction; events of runs no longer running are dropped.

        A run's progress (curve points, replays, evaluations, checkpoints) is gathered over the whole batch and
        written once per table for all runs together (server/executor/progress.py), and always before that
        run's next other event: a run's end must find its points stored. So what every run reported before its
        first other event is written first, together; the rest (rare: progress after a run's other event in the
        same batch) one run at a time, when its next other event or the batch's end comes.
        """
        events = list(events)
        with self.db.write.begin() as s:
            now = utcnow()
            ids = {run_id for run_id, _ in events}
            runs = {r.id: r for r in s.scalars(select(RunRecord).where(RunRecord.id.in_(ids)))}
            progress: dict[int, RunProgress] = {}
            changed: set[ExperimentRecord] = set()

            def write_progress(*run_ids: int) -> None:
                gathered = [(runs[r], p) for r in run_ids if (p := progress.pop(r, None)) is not None]
                if gathered:
                    write(s, gathered, now)

            # A run deleted, or cancelled while queued: nothing of it is kept.
            live = [(r, e) for r, e in events if r in runs and runs[r].status == Status.running]
            first_other: dict[int, int] = {}  # each run's first event that is not progress, by its place
            for i, (run_id, event) in enumerate(live):
                if not isinstance(event, PROGRESS):
                    first_other.setdefault(run_id, i)
            for i, (run_id, event) in enumerate(live):
                if isinstance(event, PROGRESS) and i < first_other.get(run_id, len(live)):
                    progress.setdefault(run_id, RunProgress()).add(event)
            write_progress(*progress)
            for i, (run_id, event) in enumerate(live):
                run = runs[run_id]
                if run.status != Status.running:
                    continue  # ended earlier in this batch: nothing after its end is kept
                if isinstance(event, PROGRESS):
                    if i > first_other.get(run_id, len(live)):
                        progress.setdefault(run_id, RunProgress()).add(event)
                    continue
                write_progress(run_id)
                self._apply_one(s, run, event, stop_reasons.get(run_id), now)
                if run.status != Status.running:
                    changed.add(run.experiment)
            write_progress(*list(progress))
            for exp in changed:
                refresh_status(s, exp, now)

    def _apply_one(self, s: Session, run: RunRecord, event: RunEvent, stop_reason: str | None, now: datetime) -> None:
        match event:
            case Started(pid=pid):
                run.worker_pid = pid
            case Done():
                self._finish(s, run, event, now)
            case Failed(error=error):
                self._end(run, Status.failed, now, error=error)
            case Stopped():
                self._stopped(run, stop_reason, now)
            case Exited(finished=False, reason=reason):
                self._died(run, stop_reason, reason, now)

    def _finish(self, s: Session, run: RunRecord, done: Done, now: datetime) -> None:
        curves = curve_store.read_run_metrics(s, run.id, set(EPISODE_FINALS.values()) | {"objective"})
        stored = curves["objective"][: run.episodes]
        missing = np.flatnonzero(np.isnan(np.pad(stored, (0, run.episodes - len(stored)), constant_values=np.nan)))
        if len(missing):
            # Checked, not assumed: a run is done only with every one of its episodes stored.
            self._incomplete(s, run, missing, now)
            return
        run.episodes_done = done.episodes
        last = s.execute(
            select(EvaluationRecord.objective_mean, EvaluationRecord.reached_fraction)
            .where(EvaluationRecord.run_id == run.id)
            .order_by(EvaluationRecord.episode.desc())
            .limit(1)
        ).first()
        # Every final metric by the final-performance rule (learners/analysis/finals.py), kept for the studies' results.
        run.final_metrics = final_metrics(curves, None if last is None else (last[0], last[1]))
        run.final_performance = run.final_metrics["final_performance"]
        if done.network is not None:
            exp = run.experiment
            provenance = run_provenance(
                run_spec(exp, run),
                label=run.learner,
                run_index=run.run_index,
                created_at=now,
                experiment_id=exp.id,
                experiment_name=exp.name,
                run_id=run.id,
            )
            s.add(
                NetworkRecord(
                    run_id=run.id,
                    experiment_id=exp.id,
                    learner=run.learner,
                    kind=run.kind,
                    architecture=done.network.architecture,
                    params=done.network.params,
                    provenance=provenance.model_dump(mode="json"),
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

    def _incomplete(self, s: Session, run: RunRecord, missing: np.ndarray, now: datetime) -> None:
        """A run said it was done with episodes missing: start it again where they are, like a died run."""
        first = int(missing[0])
        checkpoint = s.get(CheckpointRecord, run.id)
        if checkpoint is not None and checkpoint.episode > first:
            s.delete(checkpoint)  # it is past the hole: only an earlier start produces those episodes again
        resume = 0 if checkpoint is None or checkpoint.episode > first else checkpoint.episode
        what = f"{len(missing)} of its episodes were not stored (the first: {first}), so it was not done"
        note(run, now, first, f"{what}; resumed from episode {resume}")
        self._retry(run, f"{what}; resuming from episode {resume}", now)

    def _died(self, run: RunRecord, stop_reason: str | None, reason: str, now: datetime) -> None:
        if stop_reason is not None or run.experiment.cancel_requested:
            self._stopped(run, stop_reason, now)  # killed after a stop request: the kill was ours
            return
        note(run, now, run.episodes_done, f"the worker died ({reason})")
        self._retry(run, f"the worker died ({reason}); resuming from the last checkpoint", now, last=reason)

    def _retry(self, run: RunRecord, error: str, now: datetime, last: str | None = None) -> None:
        """Back to the queue (from its checkpoint), unless this was one restart too many: then it fails."""
        run.deaths += 1
        if run.deaths > self.retry_limit:
            last = last or error
            self._end(
                run,
                Status.failed,
                now,
                error=f"the worker died {run.deaths} times (last: {last}); retry limit {self.retry_limit} reached",
            )
        else:
            run.status = Status.queued
            run.worker_pid = None
            run.error = error

    @staticmethod
    def _end(run: RunRecord, status: Status, now: datetime, *, error: str | None) -> None:
        run.status = status
        run.finished_at = now
        run.worker_pid = None
        run.error = error


def note(run: RunRecord, now: datetime, episode: int | None, what: str) -> None:
    """Add an incident to the run's story (kept when the run finishes, unlike its `error`)."""
    run.incidents = [*(run.incidents or []), {"at": now.isoformat(), "episode": episode, "what": what}]
