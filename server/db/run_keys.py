"""Rows picked by run and a second key, as SQL that every database answers from the table's primary key.

`(run_id, block) IN (VALUES ...)`, SQLAlchemy's tuple IN, is a SCAN of the whole table in SQLite: fine on a
fresh database, but the recorder runs it for every transaction, and a database holding a reproduction's
experiments has tens of thousands of blocks. One `run_id = ? AND key IN (...)` per run, joined by OR, is a
search of the primary key for each (SQLite's MULTI-INDEX OR; PostgreSQL's bitmap OR).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from sqlalchemy import ColumnElement, Table, and_, or_


def run_keys(table: Table, key: str, keys: Mapping[int, Iterable[int]]) -> ColumnElement[bool]:
    """The rows of `table` whose (run_id, `key`) is one of `keys` (each run's id to its keys)."""
    return or_(*(and_(table.c.run_id == run_id, table.c[key].in_(list(ks))) for run_id, ks in keys.items()))
