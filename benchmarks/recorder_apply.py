"""What recording an episode costs the server: Recorder.apply's CPU time per episode, on real events.

The service's overhead over `evonav train` is mostly this: the server process stores every episode's curve
point and replay, every evaluation and checkpoint, in its one writer thread. This trains one run of each
learner (random, rule-based, neuro-evolution on `dense`, cached in a temporary file after the first time),
then records them into a fresh SQLite database as the supervisor would: each run claimed, its events pickled
and unpickled (they come over a pipe), two runs at a time interleaved, about 125 episodes of each per
transaction (the supervisor coalesces 0.5 s of events; a worker trains about 250 episodes a second). It
prints the CPU time of the apply calls per episode, and a hash of what was stored (the tables' contents
without their timestamps), so two versions of the recorder can be compared for both.

Run by hand:  .venv/bin/python benchmarks/recorder_apply.py [--episodes 2000] [--runs 2]
"""

from __future__ import annotations

import argparse
import hashlib
import pickle
import sqlite3
import tempfile
import time
from pathlib import Path

from learners.events import CurvePoints
from learners.training import RunSpec, execute
from server.db import migrate
from server.db.engine import Database
from server.db.models import RunRecord
from server.executor.events import Exited, Started
from server.executor.recorder import Recorder
from server.schemas.experiments import ExperimentCreate
from server.services.experiments import create
from server.settings import Settings
from sim.presets import load_preset

LEARNERS = ("random", "rule-based", "neuroevolution")
PER_TRANSACTION = 125  # episodes of each running run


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


def transactions(streams: list[list]) -> list[list]:
    """The events of the runs, interleaved: each transaction takes the next PER_TRANSACTION episodes of each."""
    out, pos = [], [0] * len(streams)
    while any(p < len(st) for p, st in zip(pos, streams, strict=True)):
        batch = []
        for i, st in enumerate(streams):
            episodes = 0
            while pos[i] < len(st) and episodes < PER_TRANSACTION:
                batch.append(st[pos[i]])
                if isinstance(st[pos[i]][1], CurvePoints):
                    episodes += len(st[pos[i]][1].points)
                pos[i] += 1
        out.append(batch)
    return out


def stored_hash(path: Path) -> str:
    h = hashlib.sha256()
    with sqlite3.connect(path) as con:
        for table in ("episode_replays", "evaluation_points", "checkpoints", "curve_blocks"):
            cols = [r[1] for r in con.execute(f"pragma table_info({table})") if r[1] != "created_at"]
            typed = ", ".join(cols + [f"typeof({c})" for c in cols])
            for row in con.execute(f"select {typed} from {table} order by 1, 2"):
                h.update(repr(row).encode())
    return h.hexdigest()[:16]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=2000)
    ap.add_argument("--runs", type=int, default=2, help="runs of each learner")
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
            for batch in transactions(streams):
                batch = pickle.loads(pickle.dumps(batch))  # as they arrive from the pipes
                t = time.process_time()
                recorder.apply(batch, {})
                cpu += time.process_time() - t
            recorder.apply([(run_id, Exited(finished=True, reason="done")) for run_id in ids], {})
            episodes += args.episodes * len(ids)
        db.dispose()
        print(f"{episodes} episodes recorded: Recorder.apply {cpu:.2f} CPU s, {1e6 * cpu / episodes:.0f} us an "
              f"episode; stored {stored_hash(settings.sqlite_path)}")  # fmt: skip


if __name__ == "__main__":
    main()
