"""The `evonav` command line. Subcommands are kept stable: users and later tools script against them."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence

import numpy as np

from sim import PRESETS, GoalSeekingPolicy, PathQualityPolicy, Simulator, get_platform, load_preset

POLICIES: dict[str, Callable[[np.random.Generator], PathQualityPolicy]] = {
    "goal-seeking": lambda rng: GoalSeekingPolicy(),
}


def _scenarios(args: argparse.Namespace) -> int:
    if args.json:
        print(json.dumps([{"name": p.name, "summary": p.summary} for p in PRESETS.values()]))
    else:
        width = max(len(n) for n in PRESETS)
        for p in PRESETS.values():
            print(f"{p.name:<{width}}  {p.summary}")
    return 0


def _simulate(args: argparse.Namespace) -> int:
    params = {"obstacles": args.obstacles} if args.obstacles is not None else {}
    overrides = {"platform": args.platform} if args.platform else None
    scenario = load_preset(args.scenario, overrides, **params)
    rng = np.random.default_rng(args.seed)
    policy_rng, episode_rng = rng.spawn(2)
    policy = POLICIES[args.policy](policy_rng)
    sim = Simulator(scenario, get_platform(scenario.platform))
    level = scenario.noise.level_at(0) if args.noise is None else args.noise
    result = sim.run_episode(policy, episode_rng, noise_level=level)
    summary = {"scenario": scenario.name, "platform": scenario.platform, "policy": args.policy}
    summary |= {"seed": args.seed, **result.summary()}
    if args.json:
        print(json.dumps(summary))
        return 0
    s = summary
    print(f"{s['scenario']} on {s['platform']}, policy {s['policy']}, seed {s['seed']}")
    start = s["start"]
    print(f"  start        ({start['x']:.2f}, {start['y']:.2f}) heading {start['heading_deg']:.0f} deg")
    print(f"  reached      {'yes' if s['reached'] else 'no'} after {s['time_s']:.1f} s ({s['steps']} steps)")
    print(f"  path length  {s['path_length_m']:.2f} m (straight line {s['d_best_m']:.2f} m)")
    print(f"  collision    {s['collision_time_s']:.1f} s")
    print(f"  objective    {s['objective']:.3f}")
    return 0


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="evonav", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("scenarios", help="list the preset scenarios")
    p.add_argument("--json", action="store_true", help="one JSON array")
    p.set_defaults(run=_scenarios)

    p = sub.add_parser("simulate", help="run one episode with a built-in policy")
    p.add_argument("--scenario", required=True, choices=list(PRESETS), metavar="NAME")
    p.add_argument("--platform", choices=["compact", "pioneer-3dx"], help="override the preset's")
    p.add_argument("--policy", default="goal-seeking", choices=list(POLICIES))
    p.add_argument("--obstacles", type=int, help="obstacle count (the density preset)")
    p.add_argument("--noise", type=float, help="noise level, 0.05 = 5%% (default: the preset's)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=_simulate)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return args.run(args)
    except ValueError as e:
        print(f"evonav: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
