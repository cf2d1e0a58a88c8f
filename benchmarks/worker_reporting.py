"""What reporting costs a service worker: its CPU per episode against the same training as `evonav train` does it.

One run of each learner (random, rule-based, neuro-evolution on `dense`, 2000 episodes, evaluations every 50) in
a process forked from a forkserver, trained two ways in turn: as `evonav train`'s worker does (events kept in a
list, nothing asked between episodes) and as a service worker does (events through `Outbox` onto a pipe that
another process drains, `StopCheck` on a real stop flag and parent sentinel, a `RunWatcher` looking at a real
inbox pipe). Prints each repeat's CPU seconds and the medians per episode; never asserts.

    .venv/bin/python benchmarks/worker_reporting.py [--repeats 3] [--episodes 2000]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import statistics
import threading
import time
from multiprocessing.connection import Connection

LEARNERS = ("random", "rule-based", "neuroevolution")


def drain(conn: Connection) -> None:
    try:
        while True:
            conn.recv()
    except EOFError:
        pass


def train(way: str, episodes: int, conn: Connection, stop, inbox_conn: Connection, frames: Connection, out) -> None:
    from learners.running.training import RunSpec, execute
    from server.executor.inbox import Inbox
    from server.executor.outbox import Outbox, StopCheck
    from server.executor.watching import FrameSender, RunWatcher
    from sim.presets import load_preset

    specs = [RunSpec(learner=k, scenario=load_preset("dense"), episodes=episodes, seed=11, eval_every=50,
                     eval_starts=10, checkpoint_every=100) for k in LEARNERS]  # fmt: skip
    inbox, sender = Inbox(inbox_conn), FrameSender(frames)
    t = time.process_time()
    for spec in specs:
        if way == "train":
            kept: list = []
            execute(spec, kept.append)
        else:
            outbox = Outbox(conn.send)
            watcher = RunWatcher(1, inbox, sender)
            execute(spec, outbox, should_stop=StopCheck(stop, mp.parent_process()), batch=25, watcher=watcher)
            outbox.flush()
    out.send(time.process_time() - t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--episodes", type=int, default=2000)
    args = ap.parse_args()
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(
        ["learners.running.training", "learners.running.events", "server.executor.watching", "numpy.random"]
    )
    cpu: dict[str, list[float]] = {"train": [], "service": []}
    for _ in range(args.repeats):
        for way in cpu:
            events_r, events_w = ctx.Pipe()
            inbox_r, inbox_w = ctx.Pipe()
            frames_r, frames_w = ctx.Pipe(duplex=False)
            out_r, out_w = ctx.Pipe(duplex=False)
            stop = ctx.Event()
            reader = threading.Thread(target=drain, args=(events_r,))
            reader.start()
            p = ctx.Process(target=train, args=(way, args.episodes, events_w, stop, inbox_w, frames_w, out_w))
            p.start()
            events_w.close()
            cpu[way].append(out_r.recv())
            p.join()
            reader.join()
            print(f"  {way:8s} {cpu[way][-1]:6.2f} CPU s   load {os.getloadavg()[0]:.2f}", flush=True)
    n = args.episodes * len(LEARNERS)
    median = {way: statistics.median(v) for way, v in cpu.items()}
    for way, m in median.items():
        print(f"{way}: median {m:.2f} CPU s, {1e6 * m / n:.0f} us an episode")
    print(f"the service worker's reporting: {100 * (median['service'] / median['train'] - 1):+.1f}%")


if __name__ == "__main__":
    main()
