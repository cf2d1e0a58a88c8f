"""What the curve and the replay stores share: a run's episodes kept in rows of fixed-size blocks.

Episode e of a run lives in block e // size at slot e % size. Writing episodes rewrites every block they touch:
one SELECT of those blocks, each merged with what is new, then one INSERT of the blocks that were not there and
one UPDATE of those that were, as plain SQL (the recorder does this for every running run a few times a second;
ORM objects per block were most of what it cost). Nothing in the session holds these tables' rows as objects.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache
from typing import Any

import numpy as np
from sqlalchemy import Row, Table, Update, bindparam, insert, select, update
from sqlalchemy.orm import Session

# merge(block, its stored row or None, which of the episodes are in it) -> the block's columns to store
Merge = Callable[[int, Row[Any] | None, np.ndarray], dict[str, Any]]


def write_blocks(
    session: Session, table: Table, run_id: int, episodes: np.ndarray, size: int, merge: Merge
) -> list[dict[str, Any]]:
    """Rewrite the blocks of `run_id` that `episodes` (no episode twice) fall in; returns the rows written.

    A stored row comes to `merge` with every column of the table but the key (by name, as `row.count`)."""
    blocks = episodes // size
    touched = np.unique(blocks).tolist()
    columns = [c for c in table.columns if c.name != "run_id"]
    stored = {
        row.block: row
        for row in session.execute(select(*columns).where(table.c.run_id == run_id, table.c.block.in_(touched)))
    }
    new, changed = [], []
    for block in touched:
        row = stored.get(block)
        values = {"run_id": run_id, "block": block, **merge(block, row, blocks == block)}
        (new if row is None else changed).append(values)
    with session.no_autoflush:
        if new:
            session.execute(insert(table), new)
        if changed:
            session.execute(_update(table), [{f"b_{k}": v for k, v in values.items()} for values in changed])
    return new + changed


@cache
def _update(table: Table) -> Update:
    """UPDATE one block's columns by its key, for executemany (bound as b_<column>: a bind parameter may not
    take a column's own name in an UPDATE's SET)."""
    key = (table.c.run_id == bindparam("b_run_id"), table.c.block == bindparam("b_block"))
    others = [c.name for c in table.columns if c.name not in ("run_id", "block")]
    return update(table).where(*key).values({c: bindparam(f"b_{c}") for c in others})
