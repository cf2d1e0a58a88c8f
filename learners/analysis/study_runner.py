"""A study without the service: every run of every point in worker processes, into a directory, resumable.

`run_study(plan, out, workers=...)` trains each run (point x learner x run index) and keeps it in `out/runs/`:
a finished run as `<key>.json` (its curve points, greedy evaluations, network and final metrics), a run in
progress as `<key>.partial.json` (the same up to its last checkpoint, and the checkpoint). Run again with the
same `out`, it skips the finished runs and resumes the others from their checkpoints, so an interrupted study
costs at most `checkpoint_every` episodes per run that was training. `out/study.json` holds the plan; another
plan in the same directory is refused rather than mixed in.

When every run has finished it writes `results.csv` (the rows of GET /api/studies/{id}/results), `summary.json`
(the plan, the results, every learner-against-learner comparison) and the figures of the study page as PNG and
SVG (learners/analysis/study_plots.py).

The plan is already checked (server/services/study_checks.py does that for the command line and the service alike);
this module only runs it. Issue 13's reproduction of the paper's figures runs named studies through here.
"""

from __future__ import annotations

import json
import os
import queue
import time
from concurrent.futures import FIRST_COMPLETED, wait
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
from learners.running import worker_start
from learners.running.events import Checkpoint, CurvePoints, Done, EvaluationPoint, TrainingEvent
from learners.running.training import RunSpec, execute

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


# -- one run, in a worker --------------------------------------------------------------------------------------


def _train(spec_json: str, runs_dir: str, key: str) -> str:
    spec = RunSpec.model_validate_json(spec_json)
    final = Path(runs_dir) / f"{key}.json"
    partial = Path(runs_dir) / f"{key}.partial.json"
    saved = _read_json(partial)
    points: list[dict] = saved["points"] if saved else []
    evaluations: list[dict] = saved["evaluations"] if saved else []
    checkpoint = saved["checkpoint"] if saved else None
    network: dict | None = None

    def emit(event: TrainingEvent) -> None:
        nonlocal network
        if isinstance(event, CurvePoints):
            points.extend(asdict(p) for p in event.points)
            worker_start.report_progress(len(event.points))
        elif isinstance(event, EvaluationPoint):
            evaluations.append(asdict(event))
        elif isinstance(event, Checkpoint):
            # The state is {"episode", "learner"}: what execute resumes from, sending only the episodes after it.
            _write_json(partial, {"checkpoint": event.state, "points": points, "evaluations": evaluations})
        elif isinstance(event, Done):
            network = None if event.network is None else asdict(event.network)

    execute(spec, emit, checkpoint=checkpoint)
    record = {
        "spec": json.loads(spec_json),
        "points": points,
        "evaluations": evaluations,
        "network": network,
        "finals": final_metrics_of_points(points, evaluations),
    }
    _write_json(final, record)
    partial.unlink(missing_ok=True)
    return key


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
    if (runs_dir / f"{key}.json").exists():
        return episodes
    saved = _read_json(runs_dir / f"{key}.partial.json")
    return int(saved["checkpoint"]["episode"]) if saved else 0


def progress_of(plan: StudyPlan, out: Path) -> tuple[int, int]:
    """(episodes trained, episodes in all) of this plan in `out` (finished runs and checkpoints of the others)."""
    runs_dir = out / "runs"
    units = plan.units()
    total = sum(p.episodes for p, _, _ in units)
    return sum(_episodes_done(runs_dir, run_key(p, le, r), p.episodes) for p, le, r in units), total


def run_study(plan: StudyPlan, out: Path, *, workers: int = 1, show_progress: bool = True) -> dict[str, Any]:
    """Train every run not finished yet (resuming those in progress), then write the results and figures."""
    from tqdm import tqdm  # here, not at the top: spawned workers import this module and never draw bars

    runs_dir = prepare_directory(plan, out)
    units = plan.units()
    todo = [(p, le, r) for p, le, r in units if not (runs_dir / f"{run_key(p, le, r)}.json").exists()]
    total = sum(p.episodes for p, _, _ in units)
    done = sum(_episodes_done(runs_dir, run_key(p, le, r), p.episodes) for p, le, r in units)
    started = time.perf_counter()
    ctx = worker_start.context(
        worker_start.start_method(), (*worker_start.TRAINING_MODULES, "learners.analysis.study_runner")
    )
    bar = tqdm(total=total, initial=done, unit="ep", desc=f"{plan.name[:30]}", disable=not show_progress)
    bar.set_postfix_str(f"{len(units) - len(todo)}/{len(units)} runs")
    if todo:
        progress = ctx.Queue()
        with worker_start.pool(ctx, workers, progress) as pool:
            pending = {
                pool.submit(_train, p.spec(le, r).model_dump_json(), str(runs_dir), run_key(p, le, r))
                for p, le, r in todo
            }
            finished = len(units) - len(todo)
            while pending:
                ready, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
                for future in ready:
                    future.result()  # a run that failed stops the study (its files stay for a re-run)
                    finished += 1
                    bar.set_postfix_str(f"{finished}/{len(units)} runs")
                _drain(progress, bar)
            _drain(progress, bar)
    bar.close()
    return write_outputs(plan, out, time.perf_counter() - started)


def _drain(progress: Any, bar: Any) -> None:
    while True:
        try:
            bar.update(progress.get_nowait())
        except queue.Empty:
            return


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
    from learners.analysis.study_plots import plot_results, plot_small_multiples  # matplotlib: never in the workers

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
