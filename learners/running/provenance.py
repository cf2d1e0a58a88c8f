"""Where a run's converged network came from: the provenance its network file carries.

Kept apart from the file format (learners/algorithms/network_file.py), which reads and writes any network and needs no
learner, and from the training loop, which needs no file format: this is where the two meet.
"""

from __future__ import annotations

from typing import Any

from learners.algorithms.network_file import Provenance
from learners.algorithms.registry import learner_params
from learners.running.training import RunSpec


def run_provenance(spec: RunSpec, *, label: str, run_index: int, **context: Any) -> Provenance:
    """The same fields from `evonav train` and the service: the world's and platform's names, the learner's kind and
    every parameter (defaults included), the run's seed and episodes, its label and index in its experiment;
    `context` adds what the caller knows besides (the service: its experiment and run ids, the time it was stored).
    """
    params = learner_params(spec.learner, spec.learner_params).model_dump(mode="json")
    final = spec.final_scenario()  # a staged run's network was trained last in its last stage's world
    return Provenance.current(scenario=final.name, platform=final.platform, learner=spec.learner,
                              learner_params=params, seed=spec.seed, episodes=spec.episodes, label=label,
                              run_index=run_index, **context)  # fmt: skip
