"""An experiment's learning curves and greedy-evaluation curves, as JSON-ready columns or as CSV."""

from __future__ import annotations

from collections import defaultdict
from typing import Any, NamedTuple

import numpy as np
import orjson
from sqlalchemy import select
from sqlalchemy.orm import Session

from learners.analysis import statistics
from server.db import curve_store
from server.db.models import EvaluationRecord, ExperimentRecord, RunRecord
from server.errors import InvalidInput
from server.services import aggregate

CURVE_COLUMNS = ("episode", "episode_last", "mean", "std", "ci95", "min", "max", "mean_min", "mean_max", "n")
EVALUATION_COLUMNS = ("episode", "mean", "std", "ci95", "min", "max", "reached_fraction", "n")


class _Run(NamedTuple):
    id: int
    index: int
    kind: str


def _runs_by_learner(s: Session, exp: ExperimentRecord) -> dict[str, list[_Run]]:
    rows = s.execute(
        select(RunRecord.learner, RunRecord.id, RunRecord.run_index, RunRecord.kind)
        .where(RunRecord.experiment_id == exp.id)
        .order_by(RunRecord.run_index)
    )
    out: dict[str, list[_Run]] = defaultdict(list)
    for learner, run_id, index, kind in rows:
        out[learner].append(_Run(run_id, index, kind))
    return out


def _run_values(runs: list[_Run], values: np.ndarray) -> list[dict[str, Any]]:
    # Rows of a 2-D array are views; orjson writes only contiguous arrays.
    return [{"run_id": r.id, "index": r.index, "values": np.ascontiguousarray(values[i])} for i, r in enumerate(runs)]


def ci95(std: np.ndarray, n: np.ndarray) -> np.ndarray:
    """The half-width of the 95% confidence interval of a mean over n runs whose sample standard deviation is
    `std`: t(0.975, n - 1) * sd / sqrt(n). NaN below 2 runs."""
    n = np.asarray(n, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        return statistics.t_critical_many(n - 1) * np.asarray(std) / np.sqrt(n)


def one_smoothing(smooth: int, ema: float | None) -> float | None:
    """`ema`, after checking that a moving average was not asked for too (one smoothing of a curve, not two)."""
    if ema is not None and smooth != 1:
        raise InvalidInput.at(
            ("query", "ema"), f"give smooth (a moving average) or ema (an exponential one), not both: smooth={smooth}"
        )
    return ema


def learning_curves(
    s: Session,
    exp: ExperimentRecord,
    metric: str,
    points: int | None,
    per_run: bool,
    smooth: int = 1,
    ema: float | None = None,
) -> dict[str, Any]:
    """Per learner, the statistics over runs of `metric` by episode, downsampled to `points` buckets; with
    `smooth` > 1 each run's curve is first a trailing moving average over that many episodes (the paper's
    figures), or with `ema` TensorBoard's exponential average of that weight, so the band and the confidence
    interval are those of the smoothed curves.

    Values are numpy arrays (NaN where a run has no value), for orjson to write as they are.
    """
    data = curve_store.read_experiment(s, exp.id, metric)
    return {
        "experiment_id": exp.id,
        "metric": metric,
        "episodes": exp.episodes,
        "points": points,
        "smooth": smooth,
        "ema": ema,
        "stages": stage_marks(exp),
        "learners": (learners := _learner_curves(exp, data, _runs_by_learner(s, exp), points, per_run, smooth, ema)),
        "warnings": [
            w
            for c in learners
            if (w := statistics.small_sample_warning(f"{c['learner']}'s band", int(np.max(c["n"], initial=0))))
        ],
    }


def stage_marks(exp: ExperimentRecord) -> list[dict[str, Any]] | None:
    """Where each stage of a staged experiment begins; None for an experiment of one scenario."""
    if exp.stages is None:
        return None
    return [
        {"index": i, "first_episode": st["first_episode"], "episodes": st["episodes"],
         "preset": st["scenario_request"].get("preset", "")}
        for i, st in enumerate(exp.stages)
    ]  # fmt: skip


def _learner_curves(
    exp: ExperimentRecord,
    data: dict[int, np.ndarray],
    runs_of: dict[str, list[_Run]],
    points: int | None,
    per_run: bool,
    smooth: int,
    ema: float | None = None,
) -> list[dict[str, Any]]:
    length = min(exp.episodes, max((data[r.id].size for rs in runs_of.values() for r in rs if r.id in data), default=0))
    starts = aggregate.bucket_starts(exp.episodes, points)
    learners = []
    for learner in exp.learners:
        runs = runs_of.get(learner["label"], [])
        m = aggregate.matrix([data.get(r.id, np.empty(0)) for r in runs], length)
        smoothed = statistics.exponential_average(m, ema) if ema is not None else statistics.moving_average(m, smooth)
        stats = aggregate.bucket_statistics(smoothed, starts, per_run=per_run)
        stats["ci95"] = ci95(stats["std"], stats["n"])
        curve: dict[str, Any] = {"learner": learner["label"], "kind": learner["kind"], "runs": len(runs)}
        curve |= {k: stats[k] for k in CURVE_COLUMNS}
        curve["run_values"] = _run_values(runs, stats["run_values"]) if per_run else None
        learners.append(curve)
    return learners


def study_curves(
    s: Session, study_id: int, exps: list[ExperimentRecord], metric: str, points: int, smooth: int
) -> list[dict[str, Any]]:
    """Every point's learning curves (mean over runs per learner, `points` buckets): the study page's small
    multiples, from one read of the whole study's curves."""
    data = curve_store.read_study(s, study_id, metric)
    rows = s.execute(
        select(RunRecord.experiment_id, RunRecord.learner, RunRecord.id, RunRecord.run_index, RunRecord.kind)
        .join(ExperimentRecord, ExperimentRecord.id == RunRecord.experiment_id)
        .where(ExperimentRecord.study_id == study_id)
        .order_by(RunRecord.run_index)
    )
    runs_of: dict[int, dict[str, list[_Run]]] = defaultdict(lambda: defaultdict(list))
    for exp_id, learner, run_id, index, kind in rows:
        runs_of[exp_id][learner].append(_Run(run_id, index, kind))
    out = []
    for exp in exps:
        curves = _learner_curves(exp, data, runs_of[exp.id], points, False, smooth)
        keep = ("learner", "kind", "runs", "episode", "episode_last", "mean", "ci95", "n")
        out.append(
            {"point": exp.study_point, "experiment_id": exp.id, "episodes": exp.episodes,
             "learners": [{k: c[k] for k in keep} for c in curves]}
        )  # fmt: skip
    return out


def evaluation_curves(s: Session, exp: ExperimentRecord, per_run: bool) -> dict[str, Any]:
    """Per learner and evaluation episode, the statistics over runs of the greedy evaluation."""
    rows = s.execute(
        select(EvaluationRecord.run_id, EvaluationRecord.episode, EvaluationRecord.objective_mean,
               EvaluationRecord.reached_fraction)
        .join(RunRecord, RunRecord.id == EvaluationRecord.run_id)
        .where(RunRecord.experiment_id == exp.id)
    ).all()  # fmt: skip
    episodes = np.array(sorted({episode for _, episode, _, _ in rows}), dtype=np.int64)
    column = {int(e): i for i, e in enumerate(episodes)}
    runs_of = _runs_by_learner(s, exp)
    row_of = {r.id: (learner, i) for learner, runs in runs_of.items() for i, r in enumerate(runs)}
    objective = {learner: np.full((len(runs), episodes.size), np.nan) for learner, runs in runs_of.items()}
    reached = {learner: np.full((len(runs), episodes.size), np.nan) for learner, runs in runs_of.items()}
    for run_id, episode, value, fraction in rows:
        learner, i = row_of[run_id]
        objective[learner][i, column[episode]] = value
        reached[learner][i, column[episode]] = fraction
    learners = []
    for learner in exp.learners:
        label = learner["label"]
        runs = runs_of.get(label, [])
        m = objective.get(label, np.empty((0, episodes.size)))
        stats = aggregate.across_runs(m)
        keep = stats["keep"]
        curve: dict[str, Any] = {
            "learner": label,
            "kind": learner["kind"],
            "runs": len(runs),
            "episode": episodes[keep],
        }
        curve |= {k: stats[k] for k in ("mean", "std", "min", "max", "n")}
        curve["ci95"] = ci95(stats["std"], stats["n"])
        r = reached.get(label, np.empty((0, episodes.size)))[:, keep]
        curve["reached_fraction"] = aggregate.across_runs(r)["mean"] if r.size else np.empty(0)
        curve["run_values"] = _run_values(runs, m[:, keep]) if per_run else None
        learners.append(curve)
    return {"experiment_id": exp.id, "eval_every": exp.eval_every, "eval_starts": exp.eval_starts,
            "stages": stage_marks(exp), "learners": learners}  # fmt: skip


def to_csv(result: dict[str, Any], columns: tuple[str, ...]) -> bytes:
    """One row per learner and point; with per-run values, one more column per run (run_<index>). A staged
    experiment's rows say their stage (the stage of the row's first episode), after the kind.

    Labels and kinds are [a-z0-9._-] (the schema says so), so no cell needs quoting.
    """
    run_indices = sorted({rv["index"] for c in result["learners"] for rv in c["run_values"] or ()})
    stages = result.get("stages")
    first_episodes = np.array([st["first_episode"] for st in stages or ()], dtype=np.int64)
    header = ["learner", "kind", *(["stage"] if stages else []), *columns, *(f"run_{i}" for i in run_indices)]
    lines = [",".join(header).encode()]
    for c in result["learners"]:
        n = len(c[columns[0]])
        per_run = {rv["index"]: rv["values"] for rv in c["run_values"] or ()}
        cells = [_cells(c[k]) for k in columns]
        if stages:
            episode = np.asarray(c["episode"], dtype=np.int64)
            cells.insert(0, _cells(np.searchsorted(first_episodes, episode, side="right") - 1))
        cells += [_cells(per_run[i]) if i in per_run else [b""] * n for i in run_indices]
        lines.extend(b",".join(row) for row in zip([f"{c['learner']},{c['kind']}".encode()] * n, *cells, strict=True))
    return b"\n".join(lines) + b"\n"


def _cells(values: Any) -> list[bytes]:
    # orjson writes each float in its shortest exact form, ten times faster than str(); NaN (null) is an empty cell.
    a = np.ascontiguousarray(values)
    if a.size == 0:
        return []
    return orjson.dumps(a, option=orjson.OPT_SERIALIZE_NUMPY)[1:-1].replace(b"null", b"").split(b",")
