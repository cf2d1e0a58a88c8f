"""A study's directory: its plan, its finished runs, and the results and figures written from them.

`out/study.json` holds the plan (`prepare_directory`; another plan in the same directory is refused rather than
mixed in), and `out/runs/<key>.json` each finished run (point x learner x run index: its curve points, greedy
evaluations, network and final metrics; `write_run`). The runs are trained elsewhere (the command line trains
them with the service's machinery, into a store beside them) and written here when the study has ended.

`write_outputs` then writes `results.csv` (the rows of GET /api/studies/{id}/results), `summary.json` (the plan,
the results, every learner-against-learner comparison) and the figures of the study page as PNG and SVG
(learners/analysis/study_plots.py). Issue 13's reproduction of the paper's figures reads these directories
(learners/analysis/reproduction/runs.py).
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from learners.analysis.experiment import run_seed
from learners.analysis.finals import FINAL_METRICS, final_metrics_of_points
from learners.analysis.study_statistics import (
    LearnerRuns,
    PointRuns,
    compare_rows,
    results_csv,
    results_rows,
    verdict_counts,
)
from learners.running.events import ConvergedNetwork, EpisodePoint, EvaluationPoint
from learners.running.training import RunSpec

PLAN_FILE = "study.json"
CHECKPOINT_EVERY = 100


@dataclass(frozen=True)
class PlanLearner:
    label: str
    kind: str
    params: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class PlanPoint:
    """One point: its axis values and the experiment it is (the full scenario, every learner parameter)."""

    index: int
    name: str
    values: dict[str, Any]
    scenario: dict[str, Any]
    learners: list[PlanLearner]
    episodes: int
    runs: int
    seed: int
    eval_every: int = 50
    eval_starts: int = 10

    def spec(self, learner: PlanLearner, run: int) -> RunSpec:
        return RunSpec(
            learner=learner.kind,
            learner_params=learner.params,
            scenario=self.scenario,
            episodes=self.episodes,
            seed=run_seed(self.seed, run),
            eval_every=self.eval_every,
            eval_starts=self.eval_starts,
            checkpoint_every=CHECKPOINT_EVERY,
        )


@dataclass(frozen=True)
class StudyPlan:
    name: str
    axes: list[dict[str, Any]]  # [{"path", "values"}]
    points: list[PlanPoint]
    base: dict[str, Any] = field(default_factory=dict)  # the base experiment as given

    def as_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> StudyPlan:
        points = [PlanPoint(**{**p, "learners": [PlanLearner(**le) for le in p["learners"]]}) for p in data["points"]]
        return cls(name=data["name"], axes=data["axes"], points=points, base=data.get("base", {}))

    def units(self) -> list[tuple[PlanPoint, PlanLearner, int]]:
        """Every run, in the order they are started: run r of every point and learner before run r + 1."""
        most = max((p.runs for p in self.points), default=0)
        return [(p, le, r) for r in range(most) for p in self.points if r < p.runs for le in p.learners]


def run_key(point: PlanPoint, learner: PlanLearner, run: int) -> str:
    return f"p{point.index:03d}-{learner.label}-r{run:03d}"


def _write_json(path: Path, data: Any) -> None:
    # Written whole, then renamed: a kill while writing leaves the previous file, never half of one.
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, separators=(",", ":")))
    os.replace(tmp, path)


def _read_json(path: Path) -> Any | None:
    try:
        return json.loads(path.read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return None


# -- the whole study -------------------------------------------------------------------------------------------


def prepare_directory(plan: StudyPlan, out: Path) -> Path:
    """Make `out` hold this plan; refuse a directory that holds another study."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "runs").mkdir(exist_ok=True)
    existing = _read_json(out / PLAN_FILE)
    mine = json.loads(json.dumps(plan.as_json()))
    if existing is not None and _without_runs(_normalised(existing)) != _without_runs(_normalised(mine)):
        raise ValueError(
            f"{out} holds another study ({existing.get('name')!r}, {len(existing.get('points', []))} points); "
            "give another --out, or delete it to start again"
        )
    # The same study with another number of runs is the same study: run r is seeded by r alone, so more runs
    # add to the finished ones and fewer read the first of them.
    if existing != mine:
        _write_json(out / PLAN_FILE, mine)
    return out / "runs"


def _normalised(plan: dict[str, Any]) -> dict[str, Any]:
    """A plan as this version reads it: each point's scenario and learner parameters validated and written out
    again, so a study begun by an earlier version resumes when a field added since has the default that means
    what the earlier version did (and is refused when it does not)."""
    from learners.algorithms.registry import learner_params
    from sim.scenario import Scenario

    out = json.loads(json.dumps(plan))
    for point in out.get("points", []):
        try:
            point["scenario"] = Scenario.model_validate(point["scenario"]).model_dump(mode="json")
            for le in point["learners"]:
                le["params"] = learner_params(le["kind"], le["params"]).model_dump(mode="json")
        except (KeyError, TypeError, ValueError):
            pass  # a plan this version cannot read compares as written (and differs)
    return out


def _without_runs(plan: dict[str, Any]) -> dict[str, Any]:
    out = json.loads(json.dumps(plan))
    out.get("base", {}).pop("runs", None)
    for point in out.get("points", []):
        point.pop("runs", None)
    return out


def _episodes_done(runs_dir: Path, key: str, episodes: int) -> int:
    return episodes if (runs_dir / f"{key}.json").exists() else 0


def progress_of(plan: StudyPlan, out: Path) -> tuple[int, int]:
    """(episodes trained, episodes in all) of this plan in `out` (of its finished runs)."""
    runs_dir = out / "runs"
    units = plan.units()
    total = sum(p.episodes for p, _, _ in units)
    return sum(_episodes_done(runs_dir, run_key(p, le, r), p.episodes) for p, le, r in units), total


def write_run(runs_dir: Path, key: str, spec: RunSpec, points: list[EpisodePoint],
              evaluations: list[EvaluationPoint], network: ConvergedNetwork | None) -> None:  # fmt: skip
    """`runs_dir/<key>.json`: a finished run's spec, curve points, greedy evaluations, network and final metrics."""
    rows, evals = [asdict(p) for p in points], [asdict(e) for e in evaluations]
    record = {"spec": spec.model_dump(mode="json"), "points": rows, "evaluations": evals,
              "network": None if network is None else asdict(network),
              "finals": final_metrics_of_points(rows, evals)}  # fmt: skip
    _write_json(runs_dir / f"{key}.json", record)


def point_runs(plan: StudyPlan, runs_dir: Path) -> list[PointRuns]:
    """The finished runs' finals, point by point, learner by learner (as the service's results read them)."""
    out = []
    for p in plan.points:
        learners = []
        for le in p.learners:
            records = [_read_json(runs_dir / f"{run_key(p, le, r)}.json") for r in range(p.runs)]
            finals = [rec["finals"] for rec in records if rec]
            learners.append(LearnerRuns(le.label, le.kind, p.runs, finals))
        out.append(PointRuns(p.index, p.values, learners))
    return out


def learning_curves(plan: StudyPlan, runs_dir: Path, metric: str = "objective") -> dict[int, dict[str, list]]:
    """Per point and learner, each finished run's per-episode `metric`, for the small multiples."""
    out: dict[int, dict[str, list]] = {}
    for p in plan.points:
        out[p.index] = {}
        for le in p.learners:
            runs = []
            for r in range(p.runs):
                rec = _read_json(runs_dir / f"{run_key(p, le, r)}.json")
                if rec:
                    runs.append([pt.get(metric) for pt in sorted(rec["points"], key=lambda pt: pt["episode"])])
            out[p.index][le.label] = runs
    return out


def write_outputs(plan: StudyPlan, out: Path, elapsed_s: float) -> dict[str, Any]:
    from learners.analysis.study_plots import plot_results, plot_small_multiples  # matplotlib: only for the files

    runs_dir = out / "runs"
    points = point_runs(plan, runs_dir)
    paths = [a["path"] for a in plan.axes]
    rows = results_rows(points)
    (out / "results.csv").write_text(results_csv(rows, paths))
    labels = list(dict.fromkeys(le.label for p in plan.points for le in p.learners))
    comparisons = []
    for i, a in enumerate(labels):
        for b in labels[i + 1 :]:
            rows_ab = compare_rows(points, a, b)
            comparisons.append({"a": a, "b": b, "metric": "final_performance", "counts": verdict_counts(rows_ab),
                                "rows": rows_ab})  # fmt: skip
    figures = []
    for metric in ("final_performance", "success_rate", "collision_time_s", "spl"):
        figures += plot_results(results_rows(points, metric), plan.axes, metric, out / metric)
    figures += plot_small_multiples(plan, learning_curves(plan, runs_dir), out / "curves")
    summary = {
        "name": plan.name,
        "axes": plan.axes,
        "base": plan.base,
        "points": [{"index": p.index, "name": p.name, "values": p.values} for p in plan.points],
        "runs": sum(len(p.learners) * p.runs for p in plan.points),
        "episodes": sum(len(p.learners) * p.runs * p.episodes for p in plan.points),
        "metrics": list(FINAL_METRICS),
        "definition": "per run, over its last 10% of episodes (see learners/analysis/finals.py); statistics over runs: "
        "mean, sample sd, Student's t 95% interval; comparisons: Welch's 95% interval of the difference",
        "results": rows,
        "comparisons": comparisons,
        "figures": [f.name for f in figures],
        "elapsed_s": round(elapsed_s, 2),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary
