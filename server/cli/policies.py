"""Building a scenario and a policy from command-line arguments (shared by simulate and evaluate)."""

from __future__ import annotations

import argparse

import numpy as np

from learners.network_file import load
from learners.random_driver import RandomPolicy
from learners.rule_based import RuleBasedPolicy
from sim import PLATFORMS, PRESETS, GoalSeekingPolicy, PathQualityPolicy, Scenario, load_preset

POLICIES = ("goal-seeking", "rule-based", "random", "network")


def add_scenario_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", required=True, choices=list(PRESETS), metavar="NAME", help="a preset")
    p.add_argument("--platform", choices=list(PLATFORMS), help="drive another platform than the preset's")
    p.add_argument("--obstacles", type=int, help="obstacle count, 0-20 (the density preset)")
    p.add_argument("--noise", type=float, help="noise level, 0.05 = 5%% (default: the preset's schedule)")


def scenario_from(args: argparse.Namespace) -> Scenario:
    if args.noise is not None and not 0.0 <= args.noise <= 1.0:
        raise ValueError(f"--noise {args.noise} is out of range; allowed: 0 to 1 (0.05 = 5%)")
    params = {"obstacles": args.obstacles} if args.obstacles is not None else {}
    overrides = {"platform": args.platform} if args.platform else None
    return load_preset(args.scenario, overrides, **params)


def policy_from(name: str, network: str | None, rng: np.random.Generator) -> PathQualityPolicy:
    if network is not None:
        return load(network).policy()
    if name == "network":
        raise ValueError("--policy network needs --network FILE")
    if name == "rule-based":
        return RuleBasedPolicy()
    if name == "random":
        return RandomPolicy(rng)
    return GoalSeekingPolicy()
