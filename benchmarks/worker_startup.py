"""A worker's start-up: from starting a process to the end of its first episode, and its memory.

The service and `evonav train` start their workers from a forkserver by default (learners/running/worker_start.py): one
fresh interpreter that imports the simulator and the learners once, forked for each worker; or, with
EVONAV_WORKER_START=spawn (and before the forkserver), as "spawn" processes, fresh interpreters that import
everything themselves. This times both, as the issue's target asks ("worker start-up (imports, compiled-code
cache) before its first episode"), in one run:

- spawn, native engine: a fresh interpreter, no numba;
- spawn, reference engine: the same plus numba, loading its compiled kernels from numba's cache;
- forkserver, native engine: a fork of the warm forkserver (what a worker costs once the forkserver runs);
- and, once, the forkserver's first worker, which waits for its imports (paid once per server or `evonav train`).

Memory: the worker's peak resident set (ru_maxrss) after 200 episodes of neuro-evolution on `dense`, and its
proportional share (Pss: a page shared by n processes counts 1/n; forked workers share the forkserver's imports).

Run by hand:  .venv/bin/python benchmarks/worker_startup.py [--repeats 7]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import statistics
import time

from learners.running import worker_start
from server.executor import worker as service_worker

MODULES = (*worker_start.TRAINING_MODULES, *service_worker.MODULES)  # what the service's forkserver preloads


def pss_mb() -> float:
    with open("/proc/self/smaps_rollup") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("Pss:")) / 1024


def worker(engine: str, started: float, out) -> None:
    import resource

    import learners.running.training as training
    from sim.episode import Simulator
    from sim.presets import load_preset

    if engine == "reference":
        training.Simulator = lambda scenario: Simulator(scenario, engine="reference")
    run = training.Run(training.RunSpec(learner="neuroevolution", scenario=load_preset("dense"), episodes=200, seed=0))
    run.step()
    first = time.time() - started
    while not run.done:
        run.step()
    out.send((first, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, pss_mb()))


def once(ctx, engine: str) -> tuple[float, float, float]:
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
    spawn = mp.get_context("spawn")
    once(spawn, "reference")  # numba's cache written, the file system warm

    forkserver = worker_start.context("forkserver", MODULES)
    worker_start.warm_up(forkserver)
    # The first fork waits for the forkserver's own imports; the service starts its forkserver at start-up, so
    # its first run rarely waits this long.
    print(f"the forkserver's first worker (waits for its imports, once): {once(forkserver, 'native')[0]:.3f} s")

    cases = {"spawn, native": (spawn, "native"), "spawn, reference": (spawn, "reference"),
             "forkserver, native": (forkserver, "native")}  # fmt: skip
    results: dict[str, list[tuple[float, float, float]]] = {name: [] for name in cases}
    for _ in range(args.repeats):
        for name, (ctx, engine) in cases.items():
            results[name].append(once(ctx, engine))
    for name, rows in results.items():
        first = [r[0] for r in rows]
        print(
            f"{name:>18}: start to the end of the first episode {statistics.median(first):.3f} s "
            f"(min {min(first):.3f}, max {max(first):.3f}); peak memory {statistics.median(r[1] for r in rows):.0f} "
            f"MB (Pss {statistics.median(r[2] for r in rows):.0f} MB)"
        )
    spawned, forked = (statistics.median(r[0] for r in results[k]) for k in ("spawn, native", "forkserver, native"))
    print(f"forkserver / spawn, native: {forked / spawned:.3f}")
    worker_start.stop_forkserver()


if __name__ == "__main__":
    main()
