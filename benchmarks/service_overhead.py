"""What the service costs: one experiment through `evonav serve` vs the same runs through `evonav train` (target <= 5%).

Both run the same learners, runs, episodes, seed and greedy evaluations with the same number of worker
processes. `evonav train` runs them in a process pool that lives for the whole experiment; the service starts
one process per run (so a kill -9 takes down one run only), checkpoints, and stores every point in SQLite.
Wall time: for train, the training time it prints (without writing its output files); for the service, the
experiment's created_at -> finished_at, measured by the server. CPU time: everything each way costs, start to
exit, every process included (for train: its pool and writing its files and plot; for the service: the server,
its workers, the database, answering the polls; and also without the server's own start-up, which a running
service pays once, not per experiment) - the robust number on a machine shared with other work, where
wall times swing with the neighbours' load. Prints, never asserts.

    .venv/bin/python benchmarks/service_overhead.py [--scenario dense] [--learners neuroevolution,rule-based]
        [--runs 4] [--episodes 1000] [--workers 2] [--repeats 1] [--worker-nice N] [--worker-reuse-runs N]

The service's workers run at nice 10 by default (so the API stays responsive); `evonav train` does not. On a
machine shared with other work, that alone slows the service: compare with --worker-nice 0.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

import httpx
from service_common import Server


def children_cpu_s() -> float:
    """CPU seconds of every finished child process (and their finished children) so far."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def through_train(args: argparse.Namespace, out: Path) -> float:
    cmd = [sys.executable, "-m", "server.cli", "train", "--scenario", args.scenario, "--learners", args.learners,
           "--episodes", str(args.episodes), "--runs", str(args.runs), "--workers", str(args.workers),
           "--seed", "1", "--eval-every", "50", "--quiet", "--out", str(out)]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, check=True)
    match = re.search(r"in ([0-9.]+) s", done.stdout)
    assert match, done.stdout
    return float(match.group(1))


def process_cpu_s(pid: int) -> float:
    """CPU seconds a running process has used so far (user + system, from /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def through_service(args: argparse.Namespace, data: Path) -> tuple[float, int, float]:
    settings = {} if args.worker_nice is None else {"worker_nice": args.worker_nice}
    if args.worker_reuse_runs is not None:
        settings["worker_reuse_runs"] = args.worker_reuse_runs
    server = Server(data, workers=args.workers, **settings)
    try:
        body = {"name": "overhead", "scenario": {"preset": args.scenario},
                "learners": [{"kind": k} for k in args.learners.split(",")], "episodes": args.episodes,
                "runs": args.runs, "seed": 1, "eval_every": 50, "eval_starts": 10}  # fmt: skip
        start_cpu = process_cpu_s(server.process.pid)  # the server's start-up, before there is an experiment
        exp = httpx.post(f"{server.url}/api/experiments", json=body, timeout=30).json()
        while (detail := httpx.get(f"{server.url}/api/experiments/{exp['id']}", timeout=30).json())["status"] in {
            "queued", "running"
        }:  # fmt: skip
            time.sleep(0.5)
        assert detail["status"] == "done", detail
        seconds = datetime.fromisoformat(detail["finished_at"]) - datetime.fromisoformat(detail["created_at"])
        return seconds.total_seconds(), detail["progress"]["episodes_done"], start_cpu
    finally:
        server.close()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="dense")
    p.add_argument("--learners", default="neuroevolution,rule-based")
    p.add_argument("--runs", type=int, default=4)
    p.add_argument("--episodes", type=int, default=1000)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--repeats", type=int, default=1, help="alternate train and service this many times")
    p.add_argument("--worker-nice", type=int, help="EVONAV_WORKER_NICE for the service (default: its default, 10)")
    p.add_argument("--worker-reuse-runs", type=int, help="EVONAV_WORKER_REUSE_RUNS (1: a fresh process per run)")
    args = p.parse_args()
    n_runs = args.runs * len(args.learners.split(","))
    print(f"{args.scenario}: {args.learners} x {args.runs} runs x {args.episodes} episodes = {n_runs} runs, "
          f"{args.workers} workers")  # fmt: skip
    train, service, train_cpu, service_cpu, experiment_cpu = [], [], [], [], []
    for _ in range(args.repeats):
        with tempfile.TemporaryDirectory() as tmp:
            cpu = children_cpu_s()
            train.append(through_train(args, Path(tmp) / "out"))
            train_cpu.append(children_cpu_s() - cpu)
            print(f"  evonav train   {train[-1]:7.1f} s wall   {train_cpu[-1]:7.1f} s CPU")
            cpu = children_cpu_s()
            seconds, episodes, start_cpu = through_service(args, Path(tmp) / "data")
            service.append(seconds)
            service_cpu.append(children_cpu_s() - cpu)
            experiment_cpu.append(service_cpu[-1] - start_cpu)
            print(f"  evonav serve   {service[-1]:7.1f} s wall   {service_cpu[-1]:7.1f} s CPU   "
                  f"({experiment_cpu[-1]:.1f} s without the server's start-up; {episodes} episodes)")  # fmt: skip
    for name, pick in (("best", min), ("median", statistics.median)):
        t, s, tc, sc, ec = (pick(v) for v in (train, service, train_cpu, service_cpu, experiment_cpu))
        print(f"overhead of the service, {name} of {args.repeats} each: wall {100 * (s - t) / t:+.1f}%, "
              f"CPU {100 * (sc - tc) / tc:+.1f}% ({100 * (ec - tc) / tc:+.1f}% without server start)")  # fmt: skip


if __name__ == "__main__":
    main()
