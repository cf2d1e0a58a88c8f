"""Figure 9: converged policies driven through `dense` from the same starts; how direct, how close to obstacles.

Each of figure 8's neuro-evolution networks and the rule-based navigator drive greedily from STARTS start
draws (start s: SeedSequence(seed, spawn_key=(s,)), the same for every policy). Per episode: the path length,
the mean clearance between the robot's body and the nearest obstacle (walls left out: the finding is about
obstacles) along its true path, sampled every control step, and whether it reached the destination.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from learners.algorithms.rule_based import RuleBasedPolicy
from learners.analysis.reproduction.transfer import network_policy
from sim import Simulator
from sim.policy import PathQualityPolicy
from sim.presets import load_preset
from sim.scenario import Scenario

STARTS = 20


def obstacle_clearance(scenario, x: float, y: float) -> float:
    return min((ob.clearance(x, y) for ob in scenario.obstacles), default=float("inf"))


def drive(sim: Simulator, policy: PathQualityPolicy, seed: int, s: int):
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(s,)))
    return sim.run_episode(policy, rng, start=sim.starts.sample(rng), record=True)


def measure(sim: Simulator, result) -> dict[str, Any]:
    poses = result.trajectory.true_pose
    body = sim.platform.radius_m
    clear = [obstacle_clearance(sim.scenario, x, y) - body for x, y, _ in poses]
    return {
        "path_length_m": float(result.path_length_m),
        "mean_clearance_m": float(np.mean(clear)),
        "reached": bool(result.reached),
        "objective": float(result.objective),
    }


def sample_paths(
    networks: list[dict[str, Any]], seed: int = 0, starts: int = STARTS, scenario: Scenario | None = None
) -> dict[str, Any]:
    """Per start: the rule-based episode and each network's, in `dense` or the world the networks trained in."""
    sim = Simulator(scenario or load_preset("dense"))
    rule = [measure(sim, drive(sim, RuleBasedPolicy(), seed, s)) for s in range(starts)]
    nets = [[measure(sim, drive(sim, network_policy(n), seed, s)) for s in range(starts)] for n in networks]
    return {"starts": starts, "rule-based": rule, "neuroevolution": nets}


def drawn(networks: list[dict[str, Any]], best: int, seed: int = 0, starts=(0, 1, 2)) -> dict[str, Any]:
    """True paths (x, y) of the rule-based navigator and the best network from a few starts, to draw."""
    sim = Simulator(load_preset("dense"))
    out: dict[str, Any] = {"rule-based": [], "neuroevolution": []}
    for s in starts:
        out["rule-based"].append(drive(sim, RuleBasedPolicy(), seed, s).trajectory.true_pose[:, :2].tolist())
        out["neuroevolution"].append(
            drive(sim, network_policy(networks[best]), seed, s).trajectory.true_pose[:, :2].tolist()
        )
    return out
