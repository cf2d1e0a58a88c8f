"""`evonav simulate`: one episode with a built-in policy or a saved network, and its result."""

from __future__ import annotations

import argparse
import json

import numpy as np

from server.cli.policies import POLICIES, add_scenario_arguments, policy_from, scenario_from
from sim import Simulator


def add_parser(sub) -> None:
    p = sub.add_parser("simulate", help="run one episode and print its result")
    add_scenario_arguments(p)
    p.add_argument("--policy", default="rule-based", choices=POLICIES)
    p.add_argument("--network", metavar="FILE", help="drive with a saved network (.json, .npz, .onnx)")
    p.add_argument("--seed", type=int, default=0, help="seeds the start position and the noise")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    scenario = scenario_from(args)
    policy_rng, episode_rng = np.random.default_rng(args.seed).spawn(2)
    policy = policy_from(args.policy, args.network, policy_rng)
    level = scenario.noise.level_at(0) if args.noise is None else args.noise
    result = Simulator(scenario).run_episode(policy, episode_rng, noise_level=level)
    name = "network" if args.network else args.policy
    s = {"scenario": scenario.name, "platform": scenario.platform, "policy": name, "seed": args.seed}
    s |= result.summary()
    if args.json:
        print(json.dumps(s))
        return 0
    start = s["start"]
    print(f"{s['scenario']} on {s['platform']}, policy {name}, seed {args.seed}")
    print(f"  start        ({start['x']:.2f}, {start['y']:.2f}) heading {start['heading_deg']:.0f} deg")
    print(f"  reached      {'yes' if s['reached'] else 'no'} after {s['time_s']:.1f} s ({s['steps']} steps)")
    print(f"  path length  {s['path_length_m']:.2f} m (straight line {s['d_best_m']:.2f} m)")
    print(f"  collision    {s['collision_time_s']:.1f} s")
    print(f"  objective    {s['objective']:.3f}")
    return 0
