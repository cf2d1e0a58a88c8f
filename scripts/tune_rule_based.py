"""Tune the rule-based navigator for a platform on a scenario, as the paper's section 5.1 had to: "the
probabilistic distributions" (direct_exponent, safe_min_m, safe_full_m) and, with --speed-map, "the speed control
function" (the speed map's full_speed_quality and top_speed_fraction) together.

Each setting is scored by its mean objective over `--trials` episodes from every start position, with headings
drawn from seed 12345 (table 1 is measured from other draws). Prints the best settings as JSON.

    python scripts/tune_rule_based.py --scenario lab --platform pioneer-3dx --trials 4 --speed-map
"""

import argparse
import itertools
import json

import numpy as np

from learners.algorithms.rule_based import RuleBasedParams, RuleBasedPolicy
from sim import Simulator, load_preset

DISTRIBUTIONS = list(itertools.product([1.0, 2.0, 4.0], [0.2, 0.3, 0.45, 0.6], [0.8, 1.2, 1.8, 2.5]))
SPEED_MAPS = list(itertools.product([0.6, 0.75, 0.9, 1.0], [0.4, 0.5, 0.6, 0.8, 1.0]))


def score(sim: Simulator, params: RuleBasedParams, trials: int) -> float:
    policy = RuleBasedPolicy(params)
    labels = sim.starts.labels() or [None]
    total = []
    for k, label in enumerate(labels):
        for t in range(trials):
            rng = np.random.default_rng(np.random.SeedSequence(12345, spawn_key=(k, t)))
            start = sim.starts.pose(label, rng) if label else None
            total.append(sim.run_episode(policy, rng, start=start).objective)
    return float(np.mean(total))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="lab")
    p.add_argument("--platform", default=None)
    p.add_argument("--trials", type=int, default=4)
    p.add_argument("--speed-map", action="store_true", help="tune the speed map too")
    args = p.parse_args()
    base = {"platform": args.platform} if args.platform else {}
    maps = SPEED_MAPS if args.speed_map else [None]
    results = []
    for speed_map in maps:
        overrides = dict(base)
        if speed_map is not None:
            overrides["speed_map"] = {"full_speed_quality": speed_map[0], "top_speed_fraction": speed_map[1]}
        sim = Simulator(load_preset(args.scenario, overrides))
        for de, lo, hi in DISTRIBUTIONS:
            if hi <= lo:
                continue
            params = RuleBasedParams(direct_exponent=de, safe_min_m=lo, safe_full_m=hi)
            results.append((score(sim, params, args.trials), params, overrides.get("speed_map")))
    results.sort(key=lambda r: r[0], reverse=True)
    for s, params, speed_map in results[:8]:
        print(f"{s:8.2f}  {json.dumps(params.model_dump())}  speed_map {json.dumps(speed_map)}")
    untouched = Simulator(load_preset(args.scenario, {**base, "speed_map": {}}))
    print(f"default  {score(untouched, RuleBasedParams(), args.trials):8.2f}  (default distributions, "
          "the compact robot's speed map)")  # fmt: skip


if __name__ == "__main__":
    main()
