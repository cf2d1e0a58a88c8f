"""The learners that do not learn: the random driver and the rule-based navigator (paper section 2).

They run through the same training loop as the adaptive ones, so their curves are directly comparable.
"""

from __future__ import annotations

import numpy as np

from learners.algorithms.base import Learner, LearnerParams
from learners.algorithms.random_driver import RandomPolicy
from learners.algorithms.rule_based import RuleBasedParams, RuleBasedPolicy
from sim.policy import PathQualityPolicy


class FixedPolicyLearner(Learner):
    """A learner that drives the same policy every episode and learns nothing."""

    policy: PathQualityPolicy

    def policy_for_episode(self) -> PathQualityPolicy:
        return self.policy

    def best_policy(self) -> PathQualityPolicy:
        return self.policy

    def policy_for_replay(self, network: np.ndarray | None) -> PathQualityPolicy:
        return self.policy


class RandomParams(LearnerParams):
    pass


class RandomLearner(FixedPolicyLearner):
    kind = "random"
    summary = "random driver: a random path at every step (the paper's baseline)"
    Params = RandomParams

    def __init__(self, params: RandomParams, rng: np.random.Generator) -> None:
        super().__init__(params, rng)
        self.policy = RandomPolicy(rng)


class RuleBasedLearnerParams(RuleBasedParams):
    """The rule-based navigator's parameters (figure 2): fixed for the whole run."""


class RuleBasedLearner(FixedPolicyLearner):
    kind = "rule-based"
    summary = "rule-based navigation: quality = P_direct x P_safe, no learning (figure 2)"
    Params = RuleBasedLearnerParams

    def __init__(self, params: RuleBasedLearnerParams, rng: np.random.Generator) -> None:
        super().__init__(params, rng)
        self.policy = RuleBasedPolicy(RuleBasedParams(**params.model_dump()))
