"""Shared by the service benchmarks: a live server in a subprocess, a synthetic experiment, latency statistics.

The synthetic experiment is stored the way the supervisor stores a real one (the ORM models, the curve store,
batches of 25 points), with curves shaped like real ones: each run's objective climbs from about -60 towards
-2 with run-to-run spread and per-episode noise, so the aggregation does the same work it would on real data.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import httpx
import numpy as np

from learners.analysis.experiment import run_seed
from learners.running.events import EpisodePoint
from server.db import curve_store, migrate
from server.db.base import utcnow
from server.db.engine import Database
from server.db.models import EvaluationRecord, ExperimentRecord, RunRecord
from server.status import Status
from sim.presets import load_preset

LEARNERS = ("random", "rule-based", "neuroevolution", "policy-gradient")


def populate(data_dir: Path, *, runs: int = 40, episodes: int = 2000, batch: int = 25, seed: int = 0) -> float:
    """Store a finished 4-learner experiment; returns the seconds the inserts took."""
    url = f"sqlite:///{(data_dir / 'evonav.db').resolve()}"
    data_dir.mkdir(parents=True, exist_ok=True)
    migrate.upgrade(url)
    db = Database(url)
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    with db.write.begin() as s:
        exp = ExperimentRecord(name="synthetic 4 x 40 x 2000", status=Status.done,
                               scenario_request={"preset": "dense"},
                               scenario=load_preset("dense").model_dump(mode="json"),
                               learners=[{"label": k, "kind": k, "params": {}} for k in LEARNERS], episodes=episodes,
                               runs_per_learner=runs, seed=seed, eval_every=50, eval_starts=10, checkpoint_every=100,
                               finished_at=utcnow())  # fmt: skip
        exp.runs = [RunRecord(run_index=r, learner=k, kind=k, seed=run_seed(seed, r), episodes=episodes,
                              status=Status.done, episodes_done=episodes, attempts=1)
                    for r in range(runs) for k in LEARNERS]  # fmt: skip
        s.add(exp)
        s.flush()
        run_ids = [run.id for run in exp.runs]
    e = np.arange(episodes)
    for i, run_id in enumerate(run_ids):
        final = -2.0 - 4.0 * (i % 4) + rng.normal(0, 1.5)
        rate = rng.uniform(200, 800)
        objective = final + (-60.0 - final) * np.exp(-e / rate) + rng.normal(0, 6.0, episodes)
        reached = rng.random(episodes) < 1 / (1 + np.exp(-(e - rate) / 100))
        for start in range(0, episodes, batch):
            points = [EpisodePoint(k, float(objective[k]), bool(reached[k]), time_s=20.0, path_length_m=5.0,
                                   collision_time_s=0.5, noise_level=0.0)
                      for k in range(start, min(episodes, start + batch))]  # fmt: skip
            with db.write.begin() as s:  # one transaction per event batch, like the supervisor
                curve_store.write_points(s, run_id, points)
        with db.write.begin() as s:
            for k in range(50, episodes + 1, 50):
                s.add(EvaluationRecord(run_id=run_id, episode=k, objective_mean=float(objective[k - 1]),
                                      objective_std=1.0, reached_fraction=float(reached[k - 1])))  # fmt: skip
    elapsed = time.perf_counter() - t0
    db.dispose()
    return elapsed


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """`evonav serve` on a free loopback port, in its own process group."""

    def __init__(self, data_dir: Path, **settings: Any) -> None:
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        env = {k: v for k, v in os.environ.items() if not k.startswith("EVONAV_")}
        env |= {"EVONAV_DATA_DIR": str(data_dir), **{f"EVONAV_{k.upper()}": str(v) for k, v in settings.items()}}
        data_dir.mkdir(parents=True, exist_ok=True)
        self.log = (data_dir / "server.log").open("wb")
        self.process = subprocess.Popen(
            [sys.executable, "-m", "server.cli", "serve", "--port", str(self.port), "--log-level", "warning"],
            env=env, stdout=self.log, stderr=subprocess.STDOUT, start_new_session=True,
        )  # fmt: skip
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            try:
                if httpx.get(f"{self.url}/api/health", timeout=2).status_code == 200:
                    return
            except httpx.HTTPError:
                time.sleep(0.2)
        raise RuntimeError(f"the server did not start; see {data_dir / 'server.log'}")

    def close(self) -> None:
        self.process.send_signal(signal.SIGTERM)
        try:
            self.process.wait(30)
        except subprocess.TimeoutExpired:
            os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait(10)
        self.log.close()


def stats_ms(seconds: list[float]) -> str:
    a = np.asarray(seconds) * 1000
    return f"median {np.median(a):7.1f} ms   p90 {np.percentile(a, 90):7.1f} ms   n={a.size}"
