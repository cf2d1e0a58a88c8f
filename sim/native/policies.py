"""How a policy asks to be driven by the native engine: one spec per kind of path-quality policy it knows.

A policy's `native()` (sim.policy.PathQualityPolicy) returns one of these, or None to be driven by the
reference loop. The spec holds the policy's own arrays (not copies), so what the engine computes lands where
the Python policy keeps it: the network's work buffer, the policy gradient's eligibility trace. Each spec
is the contract of the C function that transcribes that policy (sim/native/policies.c); the engine reads its
fields by these names (sim/native/policy_spec.c), and `kind` says which function.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

NETWORK, RULE_BASED, UNIFORM, GOAL_SEEKING, SOFTMAX_NETWORK = range(5)  # engine.h's enum PolicyKind


@dataclass(frozen=True, slots=True)
class Network:
    """learners.algorithms.mlp.MLPPolicy: packed float32 parameters (4H + 2) and its (H + 3, 360) float32 work
    buffer."""

    kind: ClassVar[int] = NETWORK
    hidden: int
    packed: np.ndarray
    work: np.ndarray


@dataclass(frozen=True, slots=True)
class RuleBased:
    """learners.algorithms.rule_based.RuleBasedPolicy (figure 2)."""

    kind: ClassVar[int] = RULE_BASED
    direct_exponent: float
    safe_min_m: float
    safe_full_m: float


@dataclass(frozen=True, slots=True)
class Uniform:
    """learners.algorithms.random_driver.RandomPolicy: every path a uniform draw from `rng` (a bit generator's
    capsule)."""

    kind: ClassVar[int] = UNIFORM
    rng: Any


@dataclass(frozen=True, slots=True)
class GoalSeeking:
    """sim.goal_seeking.GoalSeekingPolicy."""

    kind: ClassVar[int] = GOAL_SEEKING


@dataclass(frozen=True, slots=True)
class SoftmaxNetwork:
    """learners.algorithms.policy_gradient.StochasticPathPolicy: float64 parameters (4H + 1), its (360, H) hidden and
    (360,) quality buffers, its eligibility trace (4H + 1, updated in place) and the capsule of the generator
    it samples paths with."""

    kind: ClassVar[int] = SOFTMAX_NETWORK
    hidden: int
    params: np.ndarray
    hidden_buffer: np.ndarray
    qualities: np.ndarray
    trace: np.ndarray
    inv_scale: float
    temperature: float
    trace_decay: float
    rng: Any


NativeSpec = Network | RuleBased | Uniform | GoalSeeking | SoftmaxNetwork


def network(hidden: int, packed: np.ndarray, work: np.ndarray) -> NativeSpec:
    return Network(hidden, packed, work)


def rule_based(direct_exponent: float, safe_min_m: float, safe_full_m: float) -> NativeSpec:
    return RuleBased(float(direct_exponent), float(safe_min_m), float(safe_full_m))


def uniform(rng: np.random.Generator) -> NativeSpec:
    return Uniform(rng.bit_generator.capsule)


def goal_seeking() -> NativeSpec:
    return GoalSeeking()


def softmax_network(
    hidden: int,
    params: np.ndarray,
    hidden_buffer: np.ndarray,
    qualities: np.ndarray,
    trace: np.ndarray,
    inv_scale: float,
    temperature: float,
    trace_decay: float,
    rng: np.random.Generator,
) -> NativeSpec:
    return SoftmaxNetwork(
        hidden,
        np.ascontiguousarray(params, dtype=np.float64),
        hidden_buffer,
        qualities,
        trace,
        float(inv_scale),
        float(temperature),
        float(trace_decay),
        rng.bit_generator.capsule,
    )
