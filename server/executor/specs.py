"""A stored run's RunSpec: what a worker trains, and what a replay of one of its episodes must rebuild exactly."""

from __future__ import annotations

from typing import Any

from learners.running.stages import RunStage
from learners.running.training import RunSpec
from server.db.models import ExperimentRecord, RunRecord


def learner_params(exp: ExperimentRecord, label: str) -> dict[str, Any]:
    """The parameters `exp` gave its learner `label`."""
    for learner in exp.learners:
        if learner["label"] == label:
            return dict(learner["params"])
    raise KeyError(f"experiment {exp.id} has no learner {label!r}")


def run_spec(exp: ExperimentRecord, run: RunRecord) -> RunSpec:
    params = learner_params(exp, run.learner)
    if run.initial_network is not None:  # a first stage that starts from stored networks: this run's own
        params["initial_network"] = run.initial_network
    stages = None
    if exp.stages is not None:
        stages = [RunStage(episodes=st["episodes"], scenario=st["scenario"], fitness=st["fitness"])
                  for st in exp.stages]  # fmt: skip
    return RunSpec(
        learner=run.kind,
        learner_params=params,
        scenario=exp.scenario if stages is None else stages[0].scenario,
        stages=stages,
        episodes=run.episodes,
        seed=run.seed,
        eval_every=exp.eval_every,
        eval_starts=exp.eval_starts,
        checkpoint_every=exp.checkpoint_every,
    )
