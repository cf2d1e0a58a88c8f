"""A stored run's RunSpec: what a worker trains, and what a replay of one of its episodes must rebuild exactly."""

from __future__ import annotations

from typing import Any

from learners.training import RunSpec
from server.db.models import ExperimentRecord, RunRecord


def learner_params(exp: ExperimentRecord, label: str) -> dict[str, Any]:
    """The parameters `exp` gave its learner `label`."""
    for learner in exp.learners:
        if learner["label"] == label:
            return dict(learner["params"])
    raise KeyError(f"experiment {exp.id} has no learner {label!r}")


def run_spec(exp: ExperimentRecord, run: RunRecord) -> RunSpec:
    return RunSpec(
        learner=run.kind,
        learner_params=learner_params(exp, run.learner),
        scenario=exp.scenario,
        episodes=run.episodes,
        seed=run.seed,
        eval_every=exp.eval_every,
        eval_starts=exp.eval_starts,
        checkpoint_every=exp.checkpoint_every,
    )
