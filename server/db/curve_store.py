"""Curve points, stored compactly: blocks of CURVE_BLOCK episodes per run, one little-endian float64 array per metric.

Episode e of a run lives in block e // CURVE_BLOCK at slot e % CURVE_BLOCK, so each (run, episode) has exactly
one place: writing a point again overwrites it (nothing doubled), and a slot never written reads as NaN
(nothing invented). Resuming a run from a checkpoint first truncates the curve to the checkpoint's episode,
then the resumed worker writes the rest.

Why blocks and not a row per point: the curves endpoint reads every point of an experiment (4 learners x 40 runs
x 2000 episodes is 320,000 points) on every poll; as rows that is ~200 ms in SQLite alone, as blocks of one
metric it is 320 blobs read in about 3 ms.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Mapping
from operator import attrgetter
from typing import Any

import numpy as np
from sqlalchemy import delete, select
from sqlalchemy.orm import Session

from learners.running.curve_arrays import POINT_FIELDS, latest_rows
from learners.running.events import EpisodePoint
from server.db.blocks import Merge, write_blocks
from server.db.models import CURVE_BLOCK, CURVE_METRICS, CurveBlock, ExperimentRecord, RunRecord

DTYPE = np.dtype("<f8")


def _decode(blob: bytes | None, size: int) -> np.ndarray:
    values = np.full(size, np.nan)
    if blob is None:  # a metric added after this block was stored (SPL): no values
        return values
    stored = np.frombuffer(blob, dtype=DTYPE)
    values[: stored.size] = stored
    return values


def write_points(session: Session, run_id: int, points: Iterable[EpisodePoint]) -> int:
    """Store curve points (a later one of the same episode wins); returns the highest episode written + 1."""
    values = np.array([_FIELDS(p) for p in points], dtype=np.float64).reshape(-1, len(POINT_FIELDS))
    return write_values(session, run_id, values)


def write_values(session: Session, run_id: int, values: np.ndarray) -> int:
    """Store one run's curve points given as rows of POINT_FIELDS (`write_runs`); returns the highest episode
    written + 1 (0 when there are none)."""
    return write_runs(session, {run_id: values}).get(run_id, 0)


def write_runs(session: Session, runs: Mapping[int, np.ndarray]) -> dict[int, int]:
    """Store curve points of several runs, each given as rows of POINT_FIELDS
    (learners.running.curve_arrays.CurveArrays.values); a later row of the same episode wins. Returns each run's highest
    episode written + 1.

    Each block touched is rewritten (server/db/blocks.py), a metric at a time with numpy: the recorder writes a
    few hundred points per run and transaction, where a Python loop per point and metric was most of what
    storing a point cost.
    """
    parts = {}
    for run_id, values in runs.items():
        if len(values):
            parts[run_id] = _merging(values)
    written = write_blocks(session, CurveBlock.__table__, parts, CURVE_BLOCK)
    return {run_id: max(r["block"] * CURVE_BLOCK + r["count"] for r in rows) for run_id, rows in written.items()}


def _merging(values: np.ndarray) -> tuple[np.ndarray, Merge]:
    """A run's episodes (each once, the latest row of each) and how to merge them into a stored block."""
    episodes = values[:, 0].astype(np.int64)
    keep = latest_rows(episodes)
    values, episodes = values[keep], episodes[keep]

    def merge(block: int, row: Any, mine: np.ndarray) -> dict[str, Any]:
        slots = episodes[mine] - block * CURVE_BLOCK
        size = max(0 if row is None else row.count, int(slots.max()) + 1)
        blobs = {}
        for i, m in enumerate(CURVE_METRICS):
            column = np.full(size, np.nan) if row is None else _decode(getattr(row, m), size)
            column[slots] = values[mine, i + 1]
            blobs[m] = column.astype(DTYPE, copy=False).tobytes()
        return {"count": size, **blobs}

    return episodes, merge


_FIELDS = attrgetter(*POINT_FIELDS)
assert ("episode", *CURVE_METRICS) == POINT_FIELDS, "a stored curve block holds every metric of a point"


def truncate(session: Session, run_id: int, episodes: int) -> None:
    """Forget every point of episode >= `episodes` (what a resumed run will produce again)."""
    keep_blocks, partial = divmod(episodes, CURVE_BLOCK)
    first_dropped = keep_blocks + (1 if partial else 0)
    session.execute(delete(CurveBlock).where(CurveBlock.run_id == run_id, CurveBlock.block >= first_dropped))
    if partial:
        row = session.get(CurveBlock, (run_id, keep_blocks))
        if row is not None and row.count > partial:
            row.count = partial
            for m in CURVE_METRICS:
                blob = getattr(row, m)
                setattr(row, m, None if blob is None else blob[: partial * DTYPE.itemsize])
    session.flush()


def _assemble(rows: Iterable[tuple[int, int, int, bytes]]) -> dict[int, np.ndarray]:
    blocks: dict[int, list[tuple[int, int, bytes]]] = defaultdict(list)
    for run_id, block, count, blob in rows:
        blocks[run_id].append((block, count, blob))
    out: dict[int, np.ndarray] = {}
    for run_id, parts in blocks.items():
        size = max(block * CURVE_BLOCK + count for block, count, _ in parts)
        values = np.full(size, np.nan)
        for block, count, blob in parts:
            if blob is None:
                continue
            first = block * CURVE_BLOCK
            values[first : first + count] = np.frombuffer(blob, dtype=DTYPE, count=count)
        out[run_id] = values
    return out


def read_run(session: Session, run_id: int, metric: str = "objective") -> np.ndarray:
    """One run's values of `metric` by episode (NaN where there is no point)."""
    column = getattr(CurveBlock, _checked(metric))
    rows = session.execute(
        select(CurveBlock.run_id, CurveBlock.block, CurveBlock.count, column).where(CurveBlock.run_id == run_id)
    )
    return _assemble(rows).get(run_id, np.empty(0))


def read_run_metrics(session: Session, run_id: int, metrics: Iterable[str]) -> dict[str, np.ndarray]:
    """One run's values of several metrics by episode, in one query."""
    names = [_checked(m) for m in metrics]
    rows = session.execute(
        select(CurveBlock.block, CurveBlock.count, *(getattr(CurveBlock, m) for m in names)).where(
            CurveBlock.run_id == run_id
        )
    ).all()
    return {
        m: _assemble((run_id, block, count, blobs[i]) for block, count, *blobs in rows).get(run_id, np.empty(0))
        for i, m in enumerate(names)
    }


def read_experiment(session: Session, experiment_id: int, metric: str = "objective") -> dict[int, np.ndarray]:
    """Every run's values of `metric` by episode, keyed by run id (runs without points are absent)."""
    return _read_where(session, RunRecord.experiment_id == experiment_id, metric)


def read_study(session: Session, study_id: int, metric: str = "objective") -> dict[int, np.ndarray]:
    """The same for every run of every point of a study, in one query."""
    return _read_where(session, ExperimentRecord.study_id == study_id, metric)


def _read_where(session: Session, condition: Any, metric: str) -> dict[int, np.ndarray]:
    column = getattr(CurveBlock, _checked(metric))
    rows = session.execute(
        select(CurveBlock.run_id, CurveBlock.block, CurveBlock.count, column)
        .join(RunRecord, RunRecord.id == CurveBlock.run_id)
        .join(ExperimentRecord, ExperimentRecord.id == RunRecord.experiment_id)
        .where(condition)
    )
    return _assemble(rows)


def _checked(metric: str) -> str:
    if metric not in CURVE_METRICS:
        raise ValueError(f"unknown curve metric {metric!r}; allowed: {', '.join(CURVE_METRICS)}")
    return metric
