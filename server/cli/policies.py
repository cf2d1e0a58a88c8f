"""Building a scenario and a policy from command-line arguments (shared by simulate and evaluate)."""

from __future__ import annotations

import argparse

import numpy as np

from learners.algorithms.network_file import load
from learners.algorithms.random_driver import RandomPolicy
from learners.algorithms.rule_based import RuleBasedPolicy
from sim import PLATFORMS, PRESETS, GoalSeekingPolicy, PathQualityPolicy, Scenario, load_preset
from sim.presets import preset_parameters

POLICIES = ("goal-seeking", "rule-based", "random", "network")
PRESET_FLAG = "preset_parameter_"  # where a preset parameter's flag lands in the parsed arguments


def add_scenario_arguments(p: argparse.ArgumentParser, *, required: bool = True) -> None:
    p.add_argument("--scenario", required=required, choices=list(PRESETS), metavar="NAME", help="a preset")
    p.add_argument("--platform", choices=list(PLATFORMS), help="drive another platform than the preset's")
    # One flag per preset parameter, from the presets' parameter models (sim/presets/): checked by the preset.
    for name, presets in preset_parameters().items():
        model = presets[0].Parameters
        takes = ", ".join(preset.name for preset in presets)
        p.add_argument(f"--{name.replace('_', '-')}", dest=PRESET_FLAG + name, metavar="VALUE",
                       help=f"{model.model_fields[name].description}: {model.describe(name)} (the {takes} "
                       "preset)")  # fmt: skip
    p.add_argument("--noise", type=float, help="noise level, 0.05 = 5%% (default: the preset's schedule)")


def scenario_from(args: argparse.Namespace) -> Scenario:
    if args.noise is not None and not 0.0 <= args.noise <= 1.0:
        raise ValueError(f"--noise {args.noise} is out of range; allowed: 0 to 1 (0.05 = 5%)")
    params = {k.removeprefix(PRESET_FLAG): v for k, v in vars(args).items() if k.startswith(PRESET_FLAG)}
    overrides = {"platform": args.platform} if args.platform else None
    return load_preset(args.scenario, overrides, **{k: v for k, v in params.items() if v is not None})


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
