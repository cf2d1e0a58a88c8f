"""The paper's table 1 in evonav: networks trained on the compact robot, run unchanged on the Pioneer 3-DX in
the lab, beside the rule-based navigator with its default and with Pioneer-tuned parameters.

    python scripts/transfer_table.py out/dense --trials 10 \
        --tuned '{"direct_exponent": 1.0, "safe_min_m": 0.6, "safe_full_m": 1.8}'

For each policy and platform: objective mean +- standard deviation over `--trials` episodes per start A-E
(random heading), and the mean collision time. The network is the run whose greedy evaluation ended best; the
last row averages all the experiment's networks.
"""

import argparse
import json
from pathlib import Path

import numpy as np

from learners.network_file import load
from learners.rule_based import RuleBasedParams, RuleBasedPolicy
from sim import Simulator, load_preset


def table(sim: Simulator, policy, trials: int) -> tuple[list[tuple[float, float]], float]:
    rows, collision = [], []
    for k, label in enumerate(sim.starts.labels()):
        objectives = []
        for t in range(trials):
            rng = np.random.default_rng(np.random.SeedSequence(2024, spawn_key=(k, t)))
            r = sim.run_episode(policy, rng, start=sim.starts.pose(label, rng))
            objectives.append(r.objective)
            collision.append(r.collision_time_s)
        rows.append((float(np.mean(objectives)), float(np.std(objectives))))
    return rows, float(np.mean(collision))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("experiment", type=Path)
    p.add_argument("--trials", type=int, default=10)
    p.add_argument("--tuned", default=None, help="rule-based parameters tuned for the Pioneer, as JSON")
    args = p.parse_args()
    summary = json.loads((args.experiment / "summary.json").read_text())
    evals = {}
    for line in (args.experiment / "evaluations.csv").read_text().splitlines()[1:]:
        learner, run, episode, mean, *_ = line.split(",")
        if learner == "neuroevolution":
            evals[int(run)] = float(mean)  # the last one per run wins
    best_run = max(evals, key=evals.get)
    nets = sorted((args.experiment / "networks").glob("neuroevolution-run*.json"))
    best = load(args.experiment / "networks" / f"neuroevolution-run{best_run:02d}.json").policy()
    policies = [("rule-based (default)", RuleBasedPolicy())]
    if args.tuned:
        policies.append(
            ("rule-based (tuned for pioneer-3dx)", RuleBasedPolicy(RuleBasedParams(**json.loads(args.tuned))))
        )
    policies.append((f"neuro-evolution (run {best_run}, trained on {summary['scenario']['name']})", best))
    print("| policy | platform | A | B | C | D | E | collision s |\n|---|---|---|---|---|---|---|---|")
    for name, policy in policies:
        for platform in ("compact", "pioneer-3dx"):
            sim = Simulator(load_preset("lab", {"platform": platform}))
            rows, coll = table(sim, policy, args.trials)
            cells = " | ".join(f"{m:.1f} +- {s:.1f}" for m, s in rows)
            print(f"| {name} | {platform} | {cells} | {coll:.1f} |")
    sim = Simulator(load_preset("lab", {"platform": "pioneer-3dx"}))
    means = np.array([[m for m, _ in table(sim, load(n).policy(), max(1, args.trials // 2))[0]] for n in nets])
    cells = " | ".join(f"{m:.1f} +- {s:.1f}" for m, s in zip(means.mean(0), means.std(0), strict=True))
    print(f"| neuro-evolution, all {len(nets)} networks (mean +- sd over networks) | pioneer-3dx | {cells} | |")


if __name__ == "__main__":
    main()
