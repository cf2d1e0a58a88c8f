"""Every learner kind by name, with its parameters' schema (what the API and the launch form show)."""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import ValidationError

from learners.algorithms.base import Learner, LearnerParams
from learners.algorithms.baselines import RandomLearner, RuleBasedLearner
from learners.algorithms.neuroevolution import NeuroevolutionLearner
from learners.algorithms.policy_gradient import PolicyGradientLearner

LEARNERS: dict[str, type[Learner]] = {
    cls.kind: cls for cls in (RandomLearner, RuleBasedLearner, NeuroevolutionLearner, PolicyGradientLearner)
}


def learner_class(kind: str) -> type[Learner]:
    try:
        return LEARNERS[kind]
    except KeyError:
        raise ValueError(f"unknown learner {kind!r}; allowed: {', '.join(LEARNERS)}") from None


def learner_params(kind: str, params: dict[str, Any] | None = None) -> LearnerParams:
    """Validated parameters for `kind`; raises ValueError naming each bad field and what is allowed."""
    cls = learner_class(kind)
    try:
        return cls.Params.model_validate(params or {})
    except ValidationError as e:
        problems = "; ".join(f"{'.'.join(map(str, err['loc']))}: {err['msg']}" for err in e.errors())
        raise ValueError(f"{kind} parameters: {problems}") from None


def make_learner(kind: str, params: dict[str, Any] | LearnerParams | None, rng: np.random.Generator) -> Learner:
    cls = learner_class(kind)
    if not isinstance(params, LearnerParams):
        params = learner_params(kind, params)
    return cls(params, rng)


def describe_learners() -> list[dict[str, Any]]:
    """Each kind with its summary and its parameters' JSON schema (defaults, ranges, descriptions)."""
    return [
        {
            "kind": kind,
            "summary": cls.summary,
            "uses_network": cls.uses_network,
            "parameters": cls.Params.model_json_schema(),
        }
        for kind, cls in LEARNERS.items()
    ]
