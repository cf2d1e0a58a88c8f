"""What a recorder transaction's block writes cost when the database already holds other runs' blocks.

The recorder rewrites the curve and replay blocks of every running run a few times a second. Each such write
must find the blocks it touches by the table's primary key: a statement that scans the table instead costs in
proportion to everything stored (a reproduction's experiments are tens of thousands of blocks). This fills a
fresh SQLite database with `--other-blocks` blocks of other runs in each table, then times 8 transactions that
each write 250 episodes of two runs (curve points and replays with a network), as the recorder does, and prints
the median.

Run by hand:  .venv/bin/python benchmarks/block_writes.py [--other-blocks 0,20000,80000]
"""

from __future__ import annotations

import argparse
import sqlite3
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from learners.running.curve_arrays import POINT_FIELDS
from server.db import curve_store, migrate, replay_store
from server.db.engine import Database
from server.db.models import CURVE_BLOCK, CURVE_METRICS, REPLAY_BLOCK
from server.schemas.experiments import ExperimentCreate
from server.services.experiments import create
from server.settings import Settings

EPISODES = 250  # of each run per transaction
TRANSACTIONS = 8


def fill(path: Path, others: int) -> None:
    """`others` full blocks of runs that do not exist (1000 on), in each table, written around the ORM."""
    con = sqlite3.connect(path)
    con.execute("pragma foreign_keys = off")
    metrics = ", ".join(CURVE_METRICS)
    values = np.zeros(CURVE_BLOCK).tobytes()
    con.executemany(
        f"insert into curve_blocks (run_id, block, count, {metrics}) values (?, ?, ?{', ?' * len(CURVE_METRICS)})",
        [(1000 + i // 8, i % 8, CURVE_BLOCK, *[values] * len(CURVE_METRICS)) for i in range(others)],
    )
    networks = np.zeros((REPLAY_BLOCK, 41)).tobytes()
    con.executemany(
        "insert into replay_blocks (run_id, block, count, flags, network_size, networks) values (?, ?, ?, ?, 41, ?)",
        [(1000 + i // 8, i % 8, REPLAY_BLOCK, bytes(REPLAY_BLOCK), networks) for i in range(others)],
    )
    con.commit()
    con.close()


def median_ms(others: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        settings = Settings(data_dir=Path(tmp))
        migrate.upgrade(settings.database_url)
        db = Database(settings.database_url)
        body = {"name": "blocks", "scenario": {"preset": "dense"}, "learners": [{"kind": "neuroevolution"}],
                "episodes": EPISODES * TRANSACTIONS, "runs": 2, "seed": 1}  # fmt: skip
        create(db, settings, ExperimentCreate.model_validate(body))  # runs 1 and 2
        fill(settings.sqlite_path, others)
        times = []
        for k in range(TRANSACTIONS):
            values = np.zeros((EPISODES, len(POINT_FIELDS)))
            values[:, 0] = np.arange(EPISODES * k, EPISODES * (k + 1))
            episodes = values[:, 0].astype(np.int64)
            replays = replay_store.Rows(episodes, np.full(EPISODES, 3, np.uint8), np.ones((EPISODES, 41)), None)
            t = time.perf_counter()
            with db.write.begin() as s:
                curve_store.write_runs(s, {1: values, 2: values})
                replay_store.write_runs(s, {1: replays, 2: replays})
            times.append(time.perf_counter() - t)
        db.dispose()
        return 1000 * statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--other-blocks", default="0,20000,80000", help="comma-separated: other runs' blocks per table")
    args = ap.parse_args()
    for others in (int(n) for n in args.other_blocks.split(",")):
        print(
            f"{others:>7} other blocks per table: a transaction of two runs' blocks, median {median_ms(others):.1f} ms"
        )


if __name__ == "__main__":
    main()
