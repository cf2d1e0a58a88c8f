"""`evonav train`: a whole experiment headless, runs in parallel worker processes, results on disk."""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from learners.experiment import ExperimentConfig, run_experiment, write_outputs
from learners.registry import LEARNERS, learner_params
from server.cli.policies import add_scenario_arguments, scenario_from


def add_parser(sub) -> None:
    p = sub.add_parser("train", help="run an experiment: learners x runs x episodes, write curves and networks")
    add_scenario_arguments(p)
    p.add_argument(
        "--learners",
        default="random,rule-based,neuroevolution,policy-gradient",
        help=f"comma-separated, from: {', '.join(LEARNERS)}",
    )
    p.add_argument("--episodes", type=int, default=2000)
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--eval-every", type=int, default=50, help="greedy evaluation period, episodes (0: off)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    kinds = [k.strip() for k in args.learners.split(",") if k.strip()]
    for k in kinds:
        learner_params(k)  # fails early with the allowed names
    for name, value, low, high in (("episodes", args.episodes, 1, 1_000_000), ("runs", args.runs, 1, 1000),
                                   ("workers", args.workers, 1, 256)):  # fmt: skip
        if not low <= value <= high:
            raise ValueError(f"--{name} {value} is out of range; allowed: {low} to {high}")
    scenario = scenario_from(args)
    if args.noise is not None:
        scenario = scenario.model_copy(update={"noise": scenario.noise.model_copy(update={"level": args.noise})})
    config = ExperimentConfig(
        scenario=scenario,
        learners=[(k, {}) for k in kinds],
        episodes=args.episodes,
        runs=args.runs,
        seed=args.seed,
        workers=args.workers,
        eval_every=args.eval_every,
    )
    t0 = time.perf_counter()
    outcomes = run_experiment(config, show_progress=not args.quiet)
    elapsed = time.perf_counter() - t0
    summary = write_outputs(config, outcomes, args.out, elapsed)
    print(f"{scenario.name}: {args.runs} runs x {args.episodes} episodes in {elapsed:.1f} s -> {args.out}")
    for kind, s in summary["learners"].items():
        print(f"  {kind:<16} final {s['final_performance_mean']:8.2f} +- {s['final_performance_std']:.2f}")
    return 0
