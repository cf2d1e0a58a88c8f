"""What the curve and the replay stores share: a run's episodes kept in rows of fixed-size blocks.

Episode e of a run lives in block e // size at slot e % size. Writing episodes rewrites every block they touch:
one SELECT of those blocks, each merged with what is new, then one INSERT of the blocks that were not there and
one UPDATE of those that were, as plain SQL (the recorder does this for every running run a few times a second;
ORM objects per block were most of what it cost). The blocks of several runs are written with the same three
statements: a transaction of the recorder carries the progress of every running run, and SQLAlchemy's cost per
statement (building, caching, executing; about 0.1 ms) was most of what writing a run's blocks cost. The
blocks are picked by run (server/db/run_keys.py), so that the SELECT searches the primary key. Nothing in the
session holds these tables' rows as objects.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from functools import cache
from typing import Any

import numpy as np
from sqlalchemy import Row, Table, Update, bindparam, insert, select, update
from sqlalchemy.orm import Session

from server.db.run_keys import run_keys

# merge(block, its stored row or None, which of the episodes are in it) -> the block's columns to store
Merge = Callable[[int, Row[Any] | None, np.ndarray], dict[str, Any]]


def write_blocks(
    session: Session, table: Table, runs: Mapping[int, tuple[np.ndarray, Merge]], size: int
) -> dict[int, list[dict[str, Any]]]:
    """Rewrite the blocks that each run's episodes (no episode twice) fall in; returns each run's rows written.

    `runs` maps a run's id to its episodes and how to merge them into a block. A stored row comes to `merge`
    with every column of the table (by name, as `row.count`)."""
    touched = {}
    for run_id, (episodes, _) in runs.items():
        blocks = episodes // size
        touched[run_id] = (blocks, np.unique(blocks).tolist())
    if not touched:
        return {}
    where = run_keys(table, "block", {run_id: unique for run_id, (_, unique) in touched.items()})
    stored = {(row.run_id, row.block): row for row in session.execute(select(table).where(where))}
    new, changed = [], []
    written: dict[int, list[dict[str, Any]]] = {}
    for run_id, (blocks, unique) in touched.items():
        merge = runs[run_id][1]
        for block in unique:
            row = stored.get((run_id, block))
            values = {"run_id": run_id, "block": block, **merge(block, row, blocks == block)}
            (new if row is None else changed).append(values)
            written.setdefault(run_id, []).append(values)
    with session.no_autoflush:
        if new:
            session.execute(insert(table), new)
        if changed:
            session.execute(_update(table), [{f"b_{k}": v for k, v in values.items()} for values in changed])
    return written


@cache
def _update(table: Table) -> Update:
    """UPDATE one block's columns by its key, for executemany (bound as b_<column>: a bind parameter may not
    take a column's own name in an UPDATE's SET)."""
    key = (table.c.run_id == bindparam("b_run_id"), table.c.block == bindparam("b_block"))
    others = [c.name for c in table.columns if c.name not in ("run_id", "block")]
    return update(table).where(*key).values({c: bindparam(f"b_{c}") for c in others})
