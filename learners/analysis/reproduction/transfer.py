"""Table 1: policies driven without learning in the lab, per start A-E, on the training robot and the Pioneer.

The paper's rows: the rule-based navigator in simulation and on the real Pioneer, after the Pioneer's tuning;
neuro-evolution's network trained in simulation, run "directly" on the Pioneer with "the tuned speed controller
left in place" (section 5.2). Here "sim" is the `compact` robot in the lab room and "real" the `pioneer-3dx`
model; the Pioneer's tuned speed map is its platform's (sim/platform.py), the tuned rule-based parameters are
TUNED_RULE_BASED (both from scripts/tune_rule_based.py, on other heading draws than the ones measured here).

Every row meets the same trials: start k, trial t draws its heading from SeedSequence(seed, spawn_key=(k, t)).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from learners.algorithms.mlp import MLPArchitecture, MLPPolicy
from learners.algorithms.rule_based import RuleBasedParams, RuleBasedPolicy
from sim import Simulator
from sim.platform import COMPACT
from sim.policy import PathQualityPolicy
from sim.presets import load_preset

TRIALS = 10
# The untuned map: the compact robot's (full speed from 90% quality), on whichever platform drives.
UNTUNED_SPEED_MAP = COMPACT.speed_map.model_dump()


def network_policy(network: dict[str, Any]) -> MLPPolicy:
    return MLPPolicy(MLPArchitecture(**network["architecture"]), np.asarray(network["params"], dtype=float))


@dataclass(frozen=True)
class Condition:
    """A row of table 1: a policy, a platform and a speed map (None: the platform's own)."""

    policy: str
    platform: str
    speed_map: dict[str, float] | None

    def scenario(self):
        overrides: dict[str, Any] = {"platform": self.platform}
        if self.speed_map is not None:
            overrides["speed_map"] = self.speed_map
        return load_preset("lab", overrides)


def trials(make: Callable[[], PathQualityPolicy], condition: Condition, seed: int, n: int = TRIALS):
    """Per start label: the list of (objective, recovery time s, reached) of its n trials."""
    sim = Simulator(condition.scenario())
    out: dict[str, list[tuple[float, float, bool]]] = {}
    for k, label in enumerate(sim.starts.labels()):
        rows = []
        for t in range(n):
            rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(k, t)))
            r = sim.run_episode(make(), rng, start=sim.starts.pose(label, rng))
            rows.append((r.objective, r.recovery_time_s, bool(r.reached)))
        out[label] = rows
    return out


def table1(networks: list[dict[str, Any]], best: int, tuned: dict[str, float], seed: int = 0) -> dict[str, Any]:
    """Every row's per-trial numbers; `best` indexes the network the paper's single NE row stands for."""
    tuned_params = RuleBasedParams(**tuned)
    rows: dict[str, Any] = {}

    def rule_based(params: RuleBasedParams) -> Callable[[], PathQualityPolicy]:
        return lambda: RuleBasedPolicy(params)

    plan = {
        "rule-based, default, compact": (rule_based(RuleBasedParams()), Condition("rule-based", "compact", None)),
        "rule-based, default, pioneer-3dx (untuned speed map)": (
            rule_based(RuleBasedParams()),
            Condition("rule-based", "pioneer-3dx", UNTUNED_SPEED_MAP),
        ),
        "rule-based, tuned, pioneer-3dx": (rule_based(tuned_params), Condition("rule-based", "pioneer-3dx", None)),
        "neuro-evolution, best network, compact": (
            lambda: network_policy(networks[best]),
            Condition("neuroevolution", "compact", None),
        ),
        "neuro-evolution, best network, pioneer-3dx": (
            lambda: network_policy(networks[best]),
            Condition("neuroevolution", "pioneer-3dx", None),
        ),
    }
    for name, (make, condition) in plan.items():
        rows[name] = {"condition": condition.__dict__, "trials": trials(make, condition, seed)}
    for platform in ("compact", "pioneer-3dx"):
        condition = Condition("neuroevolution", platform, None)
        per_network = [trials(lambda net=net: network_policy(net), condition, seed) for net in networks]
        rows[f"neuro-evolution, every network, {platform}"] = {
            "condition": condition.__dict__,
            "networks": per_network,
        }
    return rows
