"""`evonav evaluate`: a saved network (or the rule-based navigator) without learning, per start position.

`evonav evaluate NET.json --scenario lab --platform pioneer-3dx --trials 10` is the paper's table 1.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from server.cli.policies import add_scenario_arguments, policy_from, scenario_from
from sim import Simulator


def add_parser(sub) -> None:
    p = sub.add_parser("evaluate", help="run a network or policy without learning, per start position")
    p.add_argument("network", nargs="?", metavar="NETWORK_FILE", help="a saved network (.json, .npz, .onnx)")
    add_scenario_arguments(p)
    p.add_argument("--policy", choices=["rule-based", "goal-seeking", "random"], help="instead of a network")
    p.add_argument("--trials", type=int, default=10, help="episodes per start position (default 10)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if (args.network is None) == (args.policy is None):
        raise ValueError("give either a NETWORK_FILE or --policy NAME")
    if not 1 <= args.trials <= 10_000:
        raise ValueError(f"--trials {args.trials} is out of range; allowed: 1 to 10000")
    scenario = scenario_from(args)
    sim = Simulator(scenario)
    root = np.random.SeedSequence(args.seed)
    policy = policy_from(args.policy or "network", args.network, np.random.default_rng(root.spawn(1)[0]))
    level = scenario.noise.level_at(0) if args.noise is None else args.noise
    labels = sim.starts.labels() or ["random"]
    rows = []
    for k, label in enumerate(labels):
        objectives, reached, collision = [], [], []
        for t in range(args.trials):
            rng = np.random.default_rng(np.random.SeedSequence(args.seed, spawn_key=(k, t)))
            start = sim.starts.pose(label, rng) if label != "random" else None
            r = sim.run_episode(policy, rng, noise_level=level, start=start)
            objectives.append(r.objective)
            reached.append(r.reached)
            collision.append(r.collision_time_s)
        rows.append(
            {
                "start": label,
                "trials": args.trials,
                "objective_mean": float(np.mean(objectives)),
                "objective_std": float(np.std(objectives)),
                "reached_fraction": float(np.mean(reached)),
                "collision_time_mean_s": float(np.mean(collision)),
            }
        )
    what = args.network or args.policy
    if args.json:
        print(json.dumps({"policy": what, "scenario": scenario.name, "platform": scenario.platform, "starts": rows}))
        return 0
    print(f"{what} on {scenario.name} / {scenario.platform}, {args.trials} trials per start")
    print(f"  {'start':<8} {'objective':>16} {'reached':>8} {'collision s':>12}")
    for row in rows:
        obj = f"{row['objective_mean']:.1f} +- {row['objective_std']:.1f}"
        print(f"  {row['start']:<8} {obj:>16} {row['reached_fraction']:>8.0%} {row['collision_time_mean_s']:>12.1f}")
    return 0
