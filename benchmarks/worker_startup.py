"""A worker's start-up: from spawning a process to the end of its first episode, and its peak memory.

The service and `evonav train` start each worker with multiprocessing's "spawn" (a fresh interpreter), which
then imports the simulator and the learners and trains. This times that, as the issue's target asks ("worker
start-up (imports, compiled-code cache) before its first episode"), for both engines: the native engine
imports no numba; the reference engine imports numba and loads its compiled kernels from numba's cache. The
peak memory (ru_maxrss) is the worker's after 200 episodes of neuro-evolution on `dense`.

Run by hand:  .venv/bin/python benchmarks/worker_startup.py [--repeats 7]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import statistics
import time


def worker(engine: str, started: float, out) -> None:
    import resource

    import learners.training as training
    from sim.episode import Simulator
    from sim.presets import load_preset

    if engine == "reference":
        training.Simulator = lambda scenario: Simulator(scenario, engine="reference")
    run = training.Run(training.RunSpec(learner="neuroevolution", scenario=load_preset("dense"), episodes=200, seed=0))
    run.step()
    first = time.time() - started
    while not run.done:
        run.step()
    out.send((first, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024))


def once(engine: str) -> tuple[float, float]:
    ctx = mp.get_context("spawn")
    parent, child = ctx.Pipe()
    started = time.time()
    p = ctx.Process(target=worker, args=(engine, started, child))
    p.start()
    result = parent.recv()
    p.join()
    return result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    once("reference")  # numba's cache written, the file system warm
    results: dict[str, list[tuple[float, float]]] = {"native": [], "reference": []}
    for _ in range(args.repeats):
        for engine in results:
            results[engine].append(once(engine))
    for engine, rows in results.items():
        first = [r[0] for r in rows]
        memory = [r[1] for r in rows]
        print(
            f"{engine:>9}: spawn to the end of the first episode {statistics.median(first):.3f} s "
            f"(min {min(first):.3f}, max {max(first):.3f}); peak memory {statistics.median(memory):.0f} MB"
        )


if __name__ == "__main__":
    main()
