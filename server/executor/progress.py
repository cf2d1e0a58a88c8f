"""A run's progress within one of the recorder's transactions: its curve points, replays, evaluations and checkpoint.

Workers report progress a few episodes at a time (a `CurvePoints` of 25 points, an evaluation every 50 episodes,
a checkpoint every 100), and a transaction carries half a second of it: for a fast learner that is several
hundred episodes, a dozen evaluations and a few checkpoints of each running run. Written event by event, that was
a curve-block rewrite (a SELECT and an UPDATE of eight 8 KB blobs) and a replay DELETE + INSERT before every
evaluation and checkpoint, and a DELETE + INSERT for each of those. Inside one transaction their order does not
matter to anyone (it commits whole, or not at all), so they are gathered here and written once per table, for
every run of the transaction together (each statement costs SQLAlchemy about 0.1 ms, whatever it carries): the
same rows as written one by one, since each table is keyed by episode (a later event for the same key
replaces an earlier one, as its DELETE + INSERT would have) and only a run's latest checkpoint is kept anyway.

What must see them stored (a run's end: `Done` reads its curve and last evaluation) is written after `write`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

from sqlalchemy import ColumnElement, delete, insert
from sqlalchemy.orm import Session

from learners.running.curve_arrays import CurveArrays
from learners.running.events import Checkpoint, CurvePoints, EvaluationPoint
from server.db import curve_store, replay_store
from server.db.models import CheckpointRecord, EvaluationRecord, RunRecord
from server.db.run_keys import run_keys

Progress = CurveArrays | CurvePoints | EvaluationPoint | Checkpoint


@dataclass
class RunProgress:
    """What one run reported since its progress was last written, in the order it came."""

    curves: list[CurveArrays] = field(default_factory=list)  # points and their replays
    evaluations: dict[int, EvaluationPoint] = field(default_factory=dict)  # by episode: the latest wins
    checkpoint: Checkpoint | None = None  # the latest: it replaces the run's stored one

    def add(self, event: Progress) -> None:
        match event:
            case CurveArrays():  # as the service's workers send them (server/executor/outbox.py)
                self.curves.append(event)
            case CurvePoints():  # as learners.running.training.execute reports them (a Ray task sends them so)
                self.curves.append(CurveArrays.of([event]))
            case EvaluationPoint(episode=episode):
                self.evaluations[episode] = event
            case Checkpoint():
                self.checkpoint = event


def write(s: Session, gathered: Sequence[tuple[RunRecord, RunProgress]], now: datetime) -> None:
    """Store what each run gathered, with one statement or two per table for all of them together."""
    curves, replays, evaluations, checkpoints = {}, {}, [], []
    for run, progress in gathered:
        if progress.curves:
            c = CurveArrays.concat(progress.curves)
            curves[run.id] = c.values
            replays[run.id] = replay_store.Rows(c.episodes, c.flags, c.networks, c.rngs)  # the rows with a replay
        evaluations += [(run.id, e) for e in progress.evaluations.values()]
        if (c := progress.checkpoint) is not None:
            checkpoints.append({"run_id": run.id, "episode": c.episode, "state": c.state, "created_at": now})
    ends = curve_store.write_runs(s, curves)
    replay_store.write_runs(s, replays)
    for run, _ in gathered:
        run.episodes_done = max(run.episodes_done, ends.get(run.id, 0))
    if evaluations:
        rows = [{"run_id": run_id, "episode": e.episode, "objective_mean": e.objective_mean,
                 "objective_std": e.objective_std, "reached_fraction": e.reached_fraction}
                for run_id, e in evaluations]  # fmt: skip
        episodes: dict[int, list[int]] = {}
        for run_id, e in evaluations:
            episodes.setdefault(run_id, []).append(e.episode)
        replace(s, EvaluationRecord, run_keys(EvaluationRecord.__table__, "episode", episodes), rows)
    if checkpoints:
        replace(
            s,
            CheckpointRecord,
            CheckpointRecord.__table__.c.run_id.in_([c["run_id"] for c in checkpoints]),
            checkpoints,
        )


def replace(s: Session, model: type, match: ColumnElement[bool], rows: list[dict[str, Any]]) -> None:
    """Delete the rows `match` selects, insert `rows`: an upsert any database does.

    As plain SQL on the table, not ORM objects: a replay every episode, an evaluation and a checkpoint every few
    dozen, where the ORM's unit of work (objects, identity map, a SELECT per merge) cost the server about two
    thirds of what recording an episode took. Nothing in the session holds these tables' rows as objects, and
    they depend on nothing pending in it, so the pending changes need not be flushed first.
    """
    table = model.__table__
    with s.no_autoflush:
        s.execute(delete(table).where(match))
        s.execute(insert(table), rows)
