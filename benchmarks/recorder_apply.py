"""What recording an episode costs the server: Recorder.apply's CPU time per episode, on real events.

The service's overhead over `evonav train` is mostly this: the server process stores every episode's curve
point and replay, every evaluation and checkpoint, in its one writer thread. This trains one run of each
learner (random, rule-based, neuro-evolution on `dense`, cached in a temporary file after the first time),
then records them into a fresh SQLite database as the supervisor would: each run claimed, its events sent as
its worker sends them (curve points as arrays, server/executor/outbox.py) pickled and unpickled (they come over
a pipe), two runs at a time interleaved, 125 episodes of each per transaction by default (the supervisor
coalesces 0.5 s of events; on `dense` a worker trains 250 to 2000 episodes a second, depending on the learner,
so --per-transaction 500 is nearer the paper-scale experiment). It prints the CPU time of the unpickling and
apply calls per episode, and a hash of what was stored (the tables' contents without their timestamps, and every
replay as the live view reads it back), so two versions of the recorder can be compared for both.

Run by hand:  .venv/bin/python benchmarks/recorder_apply.py [--episodes 2000] [--runs 2] [--per-transaction 125]
"""

from __future__ import annotations

import argparse
import hashlib
import pickle
import sqlite3
import tempfile
import time
from pathlib import Path

from learners.running.events import CurvePoints
from learners.running.training import RunSpec, execute
from server.db import migrate
from server.db.engine import Database
from server.db.models import RunRecord
from server.executor.events import Exited, Started
from server.executor.outbox import as_arrays
from server.executor.recorder import Recorder
from server.live.episodes import stored_replay
from server.schemas.experiments import ExperimentCreate
from server.services.experiments import create
from server.settings import Settings
from sim.presets import load_preset

LEARNERS = ("random", "rule-based", "neuroevolution")
PER_TRANSACTION = 125  # episodes of each running run (--per-transaction)


def events_of(episodes: int) -> dict[str, bytes]:
    cache = Path(tempfile.gettempdir()) / f"evonav-recorder-events-{episodes}.pkl"
    if cache.exists():
        return pickle.loads(cache.read_bytes())
    events = {}
    for kind in LEARNERS:
        sent: list = []
        spec = RunSpec(learner=kind, scenario=load_preset("dense"), episodes=episodes, seed=1, eval_every=50,
                       eval_starts=10, checkpoint_every=100)  # fmt: skip
        execute(spec, sent.append, batch=25)
        events[kind] = pickle.dumps(sent)
    cache.write_bytes(pickle.dumps(events))
    return events


def transactions(streams: list[list], per_transaction: int = PER_TRANSACTION) -> list[list]:
    """The events of the runs, interleaved: each transaction takes the next `per_transaction` episodes of each."""
    out, pos = [], [0] * len(streams)
    while any(p < len(st) for p, st in zip(pos, streams, strict=True)):
        batch = []
        for i, st in enumerate(streams):
            episodes = 0
            while pos[i] < len(st) and episodes < per_transaction:
                batch.append(st[pos[i]])
                if isinstance(st[pos[i]][1], CurvePoints):
                    episodes += len(st[pos[i]][1].points)
                pos[i] += 1
        out.append(batch)
    return out


def stored_hash(path: Path, db: Database, episodes: int) -> str:
    """What was stored, without timestamps: the curve, evaluation and checkpoint rows, and every episode's replay
    as the live view reads it back (so a change of how replays are laid out keeps the hash)."""
    h = hashlib.sha256()
    with sqlite3.connect(path) as con:
        for table in ("evaluation_points", "checkpoints", "curve_blocks"):
            cols = [r[1] for r in con.execute(f"pragma table_info({table})") if r[1] != "created_at"]
            typed = ", ".join(cols + [f"typeof({c})" for c in cols])
            for row in con.execute(f"select {typed} from {table} order by 1, 2"):
                h.update(repr(row).encode())
        runs = [r for (r,) in con.execute("select id from runs order by id")]
    with db.read() as s:
        for run_id in runs:
            for episode in range(episodes):
                h.update(repr(stored_replay(s, run_id, episode)).encode())
    return h.hexdigest()[:16]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=2000)
    ap.add_argument("--runs", type=int, default=2, help="runs of each learner")
    ap.add_argument("--per-transaction", type=int, default=PER_TRANSACTION, help="episodes of each run per apply")
    args = ap.parse_args()
    events = events_of(args.episodes)
    with tempfile.TemporaryDirectory() as tmp:
        settings = Settings(data_dir=Path(tmp))
        migrate.upgrade(settings.database_url)
        db = Database(settings.database_url)
        body = {"name": "recorder", "scenario": {"preset": "dense"}, "learners": [{"kind": k} for k in LEARNERS],
                "episodes": args.episodes, "runs": args.runs, "seed": 1}  # fmt: skip
        create(db, settings, ExperimentCreate.model_validate(body))
        recorder = Recorder(db, retry_limit=3)
        cpu, episodes = 0.0, 0
        while ids := recorder.queued(2):
            streams = []
            for run_id in ids:
                recorder.claim(run_id)
                with db.read() as s:
                    kind = s.get_one(RunRecord, run_id).kind
                streams.append([(run_id, e) for e in pickle.loads(events[kind])])
                recorder.apply([(run_id, Started(1))], {})
            for batch in transactions(streams, args.per_transaction):
                # Each run's events of the transaction as one message from its worker (server/executor/outbox.py),
                # pickled as for the pipe; unpickling it is the server's work, so it is timed too.
                messages = [pickle.dumps([(run_id, e) for e in as_arrays([e for r, e in batch if r == run_id])])
                            for run_id in ids]  # fmt: skip
                t = time.process_time()
                recorder.apply([pair for m in messages for pair in pickle.loads(m)], {})
                cpu += time.process_time() - t
            recorder.apply([(run_id, Exited(finished=True, reason="done")) for run_id in ids], {})
            episodes += args.episodes * len(ids)
        digest = stored_hash(settings.sqlite_path, db, args.episodes)
        db.dispose()
        print(f"{episodes} episodes recorded: unpickling and Recorder.apply {cpu:.2f} CPU s, "
              f"{1e6 * cpu / episodes:.0f} us an episode; stored {digest}")  # fmt: skip


if __name__ == "__main__":
    main()
