"""A run's progress within one of the recorder's transactions: its curve points, replays, evaluations and checkpoint.

Workers report progress a few episodes at a time (a `CurvePoints` of 25 points, an evaluation every 50 episodes,
a checkpoint every 100), and a transaction carries half a second of it: for a fast learner that is several
hundred episodes, a dozen evaluations and a few checkpoints of each running run. Written event by event, that was
a curve-block rewrite (a SELECT and an UPDATE of eight 8 KB blobs) and a replay DELETE + INSERT before every
evaluation and checkpoint, and a DELETE + INSERT for each of those. Inside one transaction their order does not
matter to anyone (it commits whole, or not at all), so they are gathered here and written once per run and
table: the same rows as written one by one, since each table is keyed by episode (a later event for the same key
replaces an earlier one, as its DELETE + INSERT would have) and only a run's latest checkpoint is kept anyway.

What must see them stored (a run's end: `Done` reads its curve and last evaluation) is written after `write`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

import numpy as np
from sqlalchemy import delete, insert
from sqlalchemy.orm import Session

from learners.events import Checkpoint, CurvePoints
from learners.training import EpisodePoint, EpisodeReplay, EvaluationPoint
from server.db import curve_store
from server.db.models import CheckpointRecord, EpisodeReplayRecord, EvaluationRecord, RunRecord

Progress = CurvePoints | EvaluationPoint | Checkpoint


@dataclass
class RunProgress:
    """What one run reported since its progress was last written, in the order it came."""

    points: list[EpisodePoint] = field(default_factory=list)
    replays: list[EpisodeReplay] = field(default_factory=list)
    evaluations: dict[int, EvaluationPoint] = field(default_factory=dict)  # by episode: the latest wins
    checkpoint: Checkpoint | None = None  # the latest: it replaces the run's stored one

    def add(self, event: Progress) -> None:
        match event:
            case CurvePoints(points=points, replays=replays):
                self.points.extend(points)
                self.replays.extend(replays)
            case EvaluationPoint(episode=episode):
                self.evaluations[episode] = event
            case Checkpoint():
                self.checkpoint = event

    def write(self, s: Session, run: RunRecord, now: datetime) -> None:
        """Store it all (one statement or two per table) and forget it."""
        if self.points:
            end = curve_store.write_points(s, run.id, self.points)
            run.episodes_done = max(run.episodes_done, end)
        if self.replays:
            _write_replays(s, run.id, self.replays)
        if self.evaluations:
            rows = [{"run_id": run.id, "episode": e.episode, "objective_mean": e.objective_mean,
                     "objective_std": e.objective_std, "reached_fraction": e.reached_fraction}
                    for e in self.evaluations.values()]  # fmt: skip
            replace(s, EvaluationRecord, {"run_id": run.id, "episode": list(self.evaluations)}, rows)
        if self.checkpoint is not None:
            c = self.checkpoint
            row = {"run_id": run.id, "episode": c.episode, "state": c.state, "created_at": now}
            replace(s, CheckpointRecord, {"run_id": run.id}, [row])
        self.points, self.replays, self.evaluations, self.checkpoint = [], [], {}, None


def _write_replays(s: Session, run_id: int, replays: list[EpisodeReplay]) -> None:
    # An episode sent again (a resumed run) replaces its row: one replay per (run, episode), like curve points.
    latest = {r.episode: r for r in replays}
    rows = [
        {
            "run_id": run_id,
            "episode": r.episode,
            "network": None if r.network is None else np.asarray(r.network, dtype="<f8").tobytes(),
            "rng": r.rng,
        }
        for r in latest.values()
    ]
    replace(s, EpisodeReplayRecord, {"run_id": run_id, "episode": list(latest)}, rows)


def replace(s: Session, model: type, key: dict[str, Any], rows: list[dict[str, Any]]) -> None:
    """Delete the rows matching `key` (a list value: any of them), insert `rows`: an upsert any database does.

    As plain SQL on the table, not ORM objects: a replay every episode, an evaluation and a checkpoint every few
    dozen, where the ORM's unit of work (objects, identity map, a SELECT per merge) cost the server about two
    thirds of what recording an episode took. Nothing in the session holds these tables' rows as objects, and
    they depend on nothing pending in it, so the pending changes need not be flushed first.
    """
    table = model.__table__
    match = [table.c[k].in_(v) if isinstance(v, list) else table.c[k] == v for k, v in key.items()]
    with s.no_autoflush:
        s.execute(delete(table).where(*match))
        s.execute(insert(table), rows)
