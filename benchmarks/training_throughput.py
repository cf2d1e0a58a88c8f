"""Training throughput per learner (episodes per second on one core) and the speed-up from 1 to 2 workers.

    .venv/bin/python benchmarks/training_throughput.py [--episodes 300] [--scenario dense]

Part 1 runs each learner's training loop in this process (one core) and reports episodes/s and control
steps/s; episodes end early when the robot arrives, so steps/s is the fairer figure across learners.
Part 2 runs the same small experiment through `evonav train` with --workers 1 and --workers 2 and reports the
wall-time ratio (target >= 1.8x on 2 cores). Medians of --repeats runs.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from learners.running.training import Run, RunSpec  # noqa: E402
from sim.presets import load_preset  # noqa: E402

LEARNERS = ["random", "rule-based", "neuroevolution", "policy-gradient"]


def one_core(scenario: str, episodes: int, repeats: int) -> None:
    print(f"one core, {scenario}, {episodes} episodes per run, median of {repeats}")
    print(f"  {'learner':<16} {'episodes/s':>11} {'steps/s':>10} {'mean steps':>11}")
    for kind in LEARNERS:
        eps, sps, mean_steps = [], [], []
        for r in range(repeats):
            spec = RunSpec(learner=kind, scenario=load_preset(scenario), episodes=episodes, seed=r, eval_every=0)
            run = Run(spec)
            run.step()  # numba kernels load or compile outside the timing
            t = time.perf_counter()
            steps = sum(round(run.step().time_s * 10) for _ in range(episodes - 1))
            dt = time.perf_counter() - t
            eps.append((episodes - 1) / dt)
            sps.append(steps / dt)
            mean_steps.append(steps / (episodes - 1))
        print(
            f"  {kind:<16} {statistics.median(eps):>11.1f} {statistics.median(sps):>10.0f} "
            f"{statistics.median(mean_steps):>11.0f}"
        )


def workers(scenario: str, episodes: int, runs: int, repeats: int) -> None:
    times: dict[int, list[float]] = {1: [], 2: []}
    for _ in range(repeats):
        for w in (1, 2):
            with tempfile.TemporaryDirectory() as out:
                cmd = [sys.executable, "-m", "server.cli", "train", "--scenario", scenario, "--learners",
                       "rule-based,neuroevolution", "--episodes", str(episodes), "--runs", str(runs),
                       "--workers", str(w), "--out", out, "--quiet", "--eval-every", "0"]  # fmt: skip
                t = time.perf_counter()
                subprocess.run(cmd, check=True, capture_output=True)
                times[w].append(time.perf_counter() - t)
    one, two = statistics.median(times[1]), statistics.median(times[2])
    ratios = [a / b for a, b in zip(times[1], times[2], strict=True)]
    print(f"evonav train, {scenario}, 2 learners x {runs} runs x {episodes} episodes, median of {repeats}")
    print(f"  1 worker  {one:7.1f} s")
    print(f"  2 workers {two:7.1f} s")
    print(f"  speed-up  {statistics.median(ratios):7.2f}x (per-pair ratios {', '.join(f'{r:.2f}' for r in ratios)})")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--scenario", default="dense")
    p.add_argument("--episodes", type=int, default=300)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--skip-workers", action="store_true")
    args = p.parse_args()
    one_core(args.scenario, args.episodes, args.repeats)
    if not args.skip_workers:
        workers(args.scenario, args.episodes, runs=4, repeats=args.repeats)


if __name__ == "__main__":
    main()
