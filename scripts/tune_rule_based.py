"""Tune the rule-based navigator's parameters for a platform on a scenario, as the paper's section 5.1 had to.

A grid over direct_exponent x safe_min_m x safe_full_m; each setting is scored by its mean objective over
`--trials` episodes from every start position. Prints the best settings and the JSON to pass to the learner.

    python scripts/tune_rule_based.py --scenario lab --platform pioneer-3dx --trials 4
"""

import argparse
import itertools
import json

import numpy as np

from learners.rule_based import RuleBasedParams, RuleBasedPolicy
from sim import Simulator, load_preset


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
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--scenario", default="lab")
    p.add_argument("--platform", default=None)
    p.add_argument("--trials", type=int, default=4)
    args = p.parse_args()
    overrides = {"platform": args.platform} if args.platform else None
    sim = Simulator(load_preset(args.scenario, overrides))
    grid = itertools.product([1.0, 2.0, 4.0], [0.2, 0.3, 0.45, 0.6], [0.8, 1.2, 1.8, 2.5])
    results = []
    for de, lo, hi in grid:
        if hi <= lo:
            continue
        params = RuleBasedParams(direct_exponent=de, safe_min_m=lo, safe_full_m=hi)
        results.append((score(sim, params, args.trials), params))
    results.sort(key=lambda r: r[0], reverse=True)
    for s, params in results[:5]:
        print(f"{s:8.2f}  {json.dumps(params.model_dump())}")
    print(f"default  {score(sim, RuleBasedParams(), args.trials):8.2f}")


if __name__ == "__main__":
    main()
