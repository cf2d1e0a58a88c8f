"""What the service costs: one experiment through `evonav serve` vs the same runs through `evonav train` (target <= 5%).

Both run the same learners, runs, episodes, seed and greedy evaluations with the same number of worker
processes. `evonav train` runs them in a process pool that lives for the whole experiment; the service trains one
run at a time per worker process (so a kill -9 takes down one run only; a process trains up to
EVONAV_WORKER_REUSE_RUNS runs), checkpoints, and stores every point in SQLite.
Wall time: for train, the training time it prints (without writing its output files); for the service, the
experiment's created_at -> finished_at, measured by the server. CPU time: everything each way costs, start to
exit, every process included (for train: its pool and writing its files and plot; for the service: the server,
its workers, the database, answering the polls; and also without the server's own start-up, which a running
service pays once, not per experiment) - the robust number on a machine shared with other work, where
wall times swing with the neighbours' load. Prints, never asserts.

    .venv/bin/python benchmarks/service_overhead.py [--scenario dense] [--learners neuroevolution,rule-based]
        [--runs 4] [--episodes 1000] [--workers 2] [--repeats 1] [--alternate] [--worker-nice N]
        [--worker-reuse-runs N] [--worker-start forkserver,spawn] [--poll-every 1.5]

The experiment is polled every --poll-every seconds (default 1.5 s, as the dashboard's experiment page polls
it; each poll costs the server 3-5 ms), only to learn that it has finished: its wall time comes from the
server's own timestamps, so polling more often measures nothing better and only adds load.

With --repeats 2 or more it also prints each pair's overhead and, over the pairs, their median, mean and the
95% t interval of the mean; --alternate runs the service first in every other pair, so a machine whose speed
drifts during the run favours neither side.

The service's workers run at nice 10 by default (so the API stays responsive); `evonav train` does not. On a
machine shared with other work, that alone slows the service: compare with --worker-nice 0.

--worker-start runs the service once per start method (EVONAV_WORKER_START) in each repeat, beside one
`evonav train` (whose workers start the platform's default way), so their ratios come from the same run. The
service's CPU is also split: the server process itself (its threads: API, supervisor, database writes) and
everything it started (workers, the forkserver). This process makes itself the reaper of orphans, so a process
that outlived the server still has its CPU counted (and is reported).
"""

from __future__ import annotations

import argparse
import ctypes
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

from learners.analysis.statistics import over_runs


def become_subreaper() -> None:
    """Orphaned descendants (a forkserver or worker outliving the server) are reparented here, not to init."""
    PR_SET_CHILD_SUBREAPER = 36
    ctypes.CDLL(None, use_errno=True).prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0)


def reap_orphans(timeout_s: float = 30.0) -> int:
    """Wait for orphans reparented here, so RUSAGE_CHILDREN counts them; returns how many there were."""
    reaped, deadline = 0, time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            pid, _ = os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:
            return reaped
        if pid:
            reaped += 1
        else:
            time.sleep(0.05)
    return reaped


def children_cpu_s() -> float:
    """CPU seconds of every finished child process (and their finished children) so far."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def through_train(args: argparse.Namespace, out: Path) -> float:
    cmd = [sys.executable, "-m", "server.cli", "train", "--scenario", args.scenario, "--learners", args.learners,
           "--episodes", str(args.episodes), "--runs", str(args.runs), "--workers", str(args.workers),
           "--seed", "1", "--eval-every", "50", "--quiet", "--out", str(out)]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, check=True)
    if orphans := reap_orphans():
        print(f"  ({orphans} processes outlived evonav train; counted)")
    match = re.search(r"in ([0-9.]+) s", done.stdout)
    assert match, done.stdout
    return float(match.group(1))


def process_cpu_s(pid: int) -> float:
    """CPU seconds a running process has used so far (user + system, from /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def through_service(args: argparse.Namespace, data: Path, start: str | None) -> tuple[float, int, float, float]:
    """(wall s, episodes, the server's CPU s at its start, the server process's own CPU s at the end)."""
    settings = {} if args.worker_nice is None else {"worker_nice": args.worker_nice}
    if args.worker_reuse_runs is not None:
        settings["worker_reuse_runs"] = args.worker_reuse_runs
    if start is not None:
        settings["worker_start"] = start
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
            time.sleep(args.poll_every)
        assert detail["status"] == "done", detail
        seconds = datetime.fromisoformat(detail["finished_at"]) - datetime.fromisoformat(detail["created_at"])
        own_cpu = process_cpu_s(server.process.pid)
        return seconds.total_seconds(), detail["progress"]["episodes_done"], start_cpu, own_cpu
    finally:
        server.close()
        if orphans := reap_orphans():
            print(f"  ({orphans} processes outlived the server; counted)")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="dense")
    p.add_argument("--learners", default="neuroevolution,rule-based")
    p.add_argument("--runs", type=int, default=4)
    p.add_argument("--episodes", type=int, default=1000)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--repeats", type=int, default=1, help="pairs of train and service (each pair one after the other)")
    p.add_argument("--alternate", action="store_true", help="run the service first in every other pair")
    p.add_argument("--worker-nice", type=int, help="EVONAV_WORKER_NICE for the service (default: its default, 10)")
    p.add_argument("--worker-reuse-runs", type=int, help="EVONAV_WORKER_REUSE_RUNS (1: a fresh process per run)")
    p.add_argument("--worker-start", help="EVONAV_WORKER_START, comma-separated: the service once per method")
    p.add_argument("--poll-every", type=float, default=1.5, help="seconds between polls of the experiment")
    args = p.parse_args()
    become_subreaper()
    starts: list[str | None] = args.worker_start.split(",") if args.worker_start else [None]
    n_runs = args.runs * len(args.learners.split(","))
    print(f"{args.scenario}: {args.learners} x {args.runs} runs x {args.episodes} episodes = {n_runs} runs, "
          f"{args.workers} workers")  # fmt: skip
    train, train_cpu = [], []
    service: dict[str | None, list[float]] = {m: [] for m in starts}
    service_cpu: dict[str | None, list[float]] = {m: [] for m in starts}
    experiment_cpu: dict[str | None, list[float]] = {m: [] for m in starts}
    for repeat in range(args.repeats):
        with tempfile.TemporaryDirectory() as tmp:
            # --alternate: every other repeat runs the service first, so a machine that drifts faster or slower
            # over the run favours neither side of the pairs.
            service_first = args.alternate and repeat % 2 == 1
            if not service_first:
                run_train(args, Path(tmp), train, train_cpu)
            for m in starts:
                cpu = children_cpu_s()
                seconds, episodes, start_cpu, own_cpu = through_service(args, Path(tmp) / f"data-{m}", m)
                service[m].append(seconds)
                service_cpu[m].append(children_cpu_s() - cpu)
                experiment_cpu[m].append(service_cpu[m][-1] - start_cpu)
                print(f"  evonav serve   {service[m][-1]:7.1f} s wall   {service_cpu[m][-1]:7.1f} s CPU   "
                      f"({experiment_cpu[m][-1]:.1f} s without the server's start-up; the server process itself "
                      f"{own_cpu:.1f} s, its workers {service_cpu[m][-1] - own_cpu:.1f} s; {episodes} episodes; "
                      f"worker start: {m or 'default'})")  # fmt: skip
            if service_first:
                run_train(args, Path(tmp), train, train_cpu)
            for m in starts:
                print(f"  pair {repeat + 1} ({'service' if service_first else 'train'} first, load "
                      f"{os.getloadavg()[0]:.1f}): wall {pct(service[m][-1], train[-1])}, CPU "
                      f"{pct(service_cpu[m][-1], train_cpu[-1])} ({pct(experiment_cpu[m][-1], train_cpu[-1])} "
                      f"without server start)")  # fmt: skip
    for m in starts:
        for name, pick in (("best", min), ("median", statistics.median)):
            t, s, tc, sc, ec = (pick(v) for v in (train, service[m], train_cpu, service_cpu[m], experiment_cpu[m]))
            print(f"overhead of the service (worker start: {m or 'default'}), {name} of {args.repeats} each: wall "
                  f"{pct(s, t)}, CPU {pct(sc, tc)} ({pct(ec, tc)} without server start)")  # fmt: skip
        if args.repeats >= 2:
            for what, a, b in (("wall", service[m], train), ("CPU", service_cpu[m], train_cpu),
                               ("CPU without server start", experiment_cpu[m], train_cpu)):  # fmt: skip
                ratios = [overhead(x, y) for x, y in zip(a, b, strict=True)]
                summary = over_runs(ratios)
                print(f"  pairs' overhead, {what}: median {statistics.median(ratios):+.1f}%, mean "
                      f"{summary.mean:+.1f}%, 95% interval of the mean {summary.ci95_low:+.1f}% to "
                      f"{summary.ci95_high:+.1f}% (n = {summary.n})")  # fmt: skip


def run_train(args: argparse.Namespace, tmp: Path, train: list[float], train_cpu: list[float]) -> None:
    cpu = children_cpu_s()
    train.append(through_train(args, tmp / "out"))
    train_cpu.append(children_cpu_s() - cpu)
    print(f"  evonav train   {train[-1]:7.1f} s wall   {train_cpu[-1]:7.1f} s CPU")


def overhead(service: float, train: float) -> float:
    """The service's overhead over `evonav train`, in percent."""
    return 100 * (service - train) / train


def pct(service: float, train: float) -> str:
    return f"{overhead(service, train):+.1f}%"


if __name__ == "__main__":
    main()
