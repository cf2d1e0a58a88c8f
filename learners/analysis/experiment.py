"""An experiment's runs and the files the command line writes of them: several learners x several runs of one
scenario (or of stages), their curves, evaluations, networks, summary and figure.

Run r of every learner gets the same run seed, so all learners meet the same sequence of episode starts. The runs
are trained by the service's machinery (server/cli/runner.py); this module only describes and writes them.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from learners.algorithms.mlp import MLPArchitecture
from learners.analysis.finals import FINAL_PERFORMANCE, final_performance
from learners.analysis.statistics import final_mean, over_runs
from learners.running.events import ConvergedNetwork, EpisodePoint, EvaluationPoint
from learners.running.stages import RunStage, first_episodes
from learners.running.training import RunSpec
from sim.scenario import Scenario


def run_seed(experiment_seed: int, run: int) -> int:
    """The seed of run `run`: the same for every learner of the experiment."""
    return int(np.random.SeedSequence(experiment_seed, spawn_key=(run,)).generate_state(1, np.uint64)[0] >> 1)


@dataclass
class RunOutcome:
    learner: str
    run: int
    seed: int
    points: list[EpisodePoint] = field(default_factory=list)
    evaluations: list[EvaluationPoint] = field(default_factory=list)
    network: ConvergedNetwork | None = None
    wall_s: float | None = None  # the run's own wall-clock time in its worker

    @property
    def final_performance(self) -> float | None:
        return final_performance([p.objective for p in self.points])

    @property
    def final_reached_fraction(self) -> float | None:
        return final_mean([float(p.reached) for p in self.points])


@dataclass(frozen=True)
class LearnerEntry:
    """One learner of an experiment: its kind, its parameters, and the label its curves go under (two
    entries may share a kind with different parameters)."""

    label: str
    kind: str
    params: dict[str, Any] = field(default_factory=dict)


@dataclass
class ExperimentSpec:
    scenario: Scenario
    learners: list[LearnerEntry]
    episodes: int
    runs: int
    seed: int
    workers: int
    eval_every: int = 50
    eval_starts: int = 10
    # A staged experiment (learners/running/stages.py): `scenario` is then the first stage's, `episodes` their sum.
    stages: list[RunStage] | None = None

    @classmethod
    def staged(cls, stages: list[RunStage], **fields: Any) -> ExperimentSpec:
        return cls(scenario=stages[0].scenario, episodes=sum(st.episodes for st in stages), stages=stages, **fields)

    def specs(self) -> list[tuple[str, int, RunSpec]]:
        return [
            (
                entry.label,
                r,
                RunSpec(
                    learner=entry.kind,
                    learner_params=entry.params,
                    scenario=self.scenario,
                    episodes=self.episodes,
                    seed=run_seed(self.seed, r),
                    eval_every=self.eval_every,
                    eval_starts=self.eval_starts,
                    stages=self.stages,
                ),
            )
            for r in range(self.runs)
            for entry in self.learners
        ]


# -- output files -----------------------------------------------------------------------------------------

CURVE_COLUMNS = ["learner", "run", "episode", "objective", "reached", "time_s", "path_length_m",
                 "collision_time_s", "noise_level"]  # fmt: skip


def _stage_column(config: ExperimentSpec) -> list[int] | None:
    """Each episode's stage (a staged experiment's curves.csv has a `stage` column; one of one scenario not)."""
    if config.stages is None:
        return None
    firsts = first_episodes(config.stages)
    return [sum(k >= f for f in firsts) - 1 for k in range(config.episodes)]


def write_outputs(config: ExperimentSpec, outcomes: list[RunOutcome], out: Path, elapsed_s: float) -> dict:
    # here, not at the top: onnx and matplotlib are for the files, not for what only needs run_seed (the service)
    from learners.algorithms.network_file import Network, save_json
    from learners.analysis.plots import plot_curves
    from learners.running.provenance import run_provenance

    out.mkdir(parents=True, exist_ok=True)
    stage_of = _stage_column(config)
    with (out / "curves.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CURVE_COLUMNS + (["stage"] if stage_of else []))
        for o in outcomes:
            for p in o.points:
                extra = [stage_of[p.episode]] if stage_of else []
                w.writerow([o.learner, o.run] + [getattr(p, c) for c in CURVE_COLUMNS[2:]] + extra)
    with (out / "evaluations.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["learner", "run", "episode", "objective_mean", "objective_std", "reached_fraction"])
        for o in outcomes:
            for e in o.evaluations:
                w.writerow([o.learner, o.run, e.episode, e.objective_mean, e.objective_std, e.reached_fraction])

    nets = out / "networks"
    specs = {(label, r): spec for label, r, spec in config.specs()}
    for o in outcomes:
        if o.network is None:
            continue
        arch = MLPArchitecture(**o.network.architecture)
        prov = run_provenance(specs[o.learner, o.run], label=o.learner, run_index=o.run)
        nets.mkdir(exist_ok=True)
        save_json(Network.from_params(arch, np.array(o.network.params), provenance=prov),
                  nets / f"{o.learner}-run{o.run:02d}.json")  # fmt: skip

    summary = experiment_summary(config, outcomes, elapsed_s)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    boundaries = []
    if config.stages is not None:
        firsts = first_episodes(config.stages)
        boundaries = [(firsts[i], f"stage {i + 1}: {st.scenario.name}") for i, st in enumerate(config.stages) if i]
    title = " then ".join(st.scenario.name for st in config.stages or [RunStage(episodes=1, scenario=config.scenario)])
    plot_curves(outcomes, out / "curves.png", title=f"{title}: {config.runs} runs", boundaries=boundaries)
    return summary


def experiment_summary(config: ExperimentSpec, outcomes: list[RunOutcome], elapsed_s: float) -> dict:
    """summary.json: the experiment's settings and, per learner, its finals over runs (the sample sd: `null`
    with one run)."""
    learners: dict[str, Any] = {}
    for entry in config.learners:
        kind = entry.label
        mine = [o for o in outcomes if o.learner == kind]
        runs = [o.final_performance for o in mine]
        finals = over_runs(runs)
        evals = over_runs(o.evaluations[-1].objective_mean for o in mine if o.evaluations)
        reached = over_runs(o.final_reached_fraction for o in mine)
        learners[kind] = {
            "kind": entry.kind,
            "params": entry.params,
            "runs": len(mine),
            "final_performance_mean": finals.mean,
            "final_performance_std": finals.sd,
            "final_performance_runs": runs,
            "final_reached_fraction": reached.mean,
            "final_greedy_evaluation_mean": evals.mean,
            "final_greedy_evaluation_std": evals.sd,
        }
    stages = None
    if config.stages is not None:
        stages = [
            {"index": i, "first_episode": first, "episodes": st.episodes, "fitness": st.fitness,
             "scenario": st.scenario.model_dump(mode="json")}
            for i, (st, first) in enumerate(zip(config.stages, first_episodes(config.stages), strict=True))
        ]  # fmt: skip
    return {
        "scenario": config.scenario.model_dump(mode="json"),
        **({"stages": stages} if stages is not None else {}),
        "episodes": config.episodes,
        "runs": config.runs,
        "seed": config.seed,
        "workers": config.workers,
        "final_performance": FINAL_PERFORMANCE,
        "elapsed_s": round(elapsed_s, 2),
        "learners": learners,
    }
