"""A study's results: per point and learner, statistics over runs of each run's final metrics, and
learner-against-learner comparisons. Pure functions of the runs' finals (learners/analysis/finals.py), so the service's
results and `evonav study`'s results.csv are the same rows.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from learners.analysis.finals import DESCRIPTIONS, FINAL_METRICS
from learners.analysis.statistics import Summary, over_runs, welch

STATS = ("n", "mean", "sd", "ci95_low", "ci95_high")


@dataclass
class LearnerRuns:
    """One learner at one point: how many runs it has, and the finals of those that finished."""

    label: str
    kind: str
    runs: int
    finals: list[Mapping[str, float | None]] = field(default_factory=list)

    def summary(self, metric: str) -> Summary:
        return over_runs(f.get(metric) for f in self.finals)


@dataclass
class PointRuns:
    index: int
    values: dict[str, Any]
    learners: list[LearnerRuns]
    experiment_id: int | None = None


def check_metric(metric: str) -> str:
    if metric not in FINAL_METRICS:
        raise ValueError(f"unknown metric {metric!r}; allowed: {', '.join(FINAL_METRICS)}")
    return metric


def metric_descriptions() -> list[dict[str, Any]]:
    return [
        {"name": m.name, "label": m.label, "unit": m.unit, "higher_is_better": m.higher_is_better}
        for m in DESCRIPTIONS.values()
    ]


def results_rows(points: Sequence[PointRuns], metric: str = "final_performance") -> list[dict[str, Any]]:
    """A row per point and learner: its axis values, the statistics of `metric` over finished runs (n, mean,
    sd, ci95_low, ci95_high), and under `metrics` the same for every final metric."""
    check_metric(metric)
    rows = []
    for p in points:
        for le in p.learners:
            every = {m: le.summary(m).as_dict() for m in FINAL_METRICS}
            rows.append(
                {
                    "point": p.index,
                    "experiment_id": p.experiment_id,
                    "values": p.values,
                    "learner": le.label,
                    "kind": le.kind,
                    "runs": le.runs,
                    **every[metric],
                    "metrics": every,
                }
            )
    return rows


def compare_rows(
    points: Sequence[PointRuns], a: str, b: str, metric: str = "final_performance"
) -> list[dict[str, Any]]:
    """Per point: mean(a) - mean(b) of `metric` with Welch's 95% interval and the verdict
    (learners/analysis/statistics.py), and which learner is better by that verdict given the metric's direction (None:
    no difference shown)."""
    check_metric(metric)
    higher = DESCRIPTIONS[metric].higher_is_better
    rows = []
    for p in points:
        by_label = {le.label: le for le in p.learners}
        sa = by_label[a].summary(metric) if a in by_label else over_runs(())
        sb = by_label[b].summary(metric) if b in by_label else over_runs(())
        d = welch(sa, sb)
        better = None
        if d.verdict in ("exceeds", "below"):
            better = a if (d.verdict == "exceeds") == higher else b
        rows.append(
            {
                "point": p.index,
                "experiment_id": p.experiment_id,
                "values": p.values,
                "a": sa.as_dict(),
                "b": sb.as_dict(),
                **d.as_dict(),
                "better": better,
            }
        )
    return rows


def verdict_counts(rows: Sequence[Mapping[str, Any]]) -> dict[str, int]:
    counts = {"exceeds": 0, "matches": 0, "below": 0, "undecided": 0}
    for r in rows:
        counts[r["verdict"] or "undecided"] += 1
    return counts


def _cell(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, dict | list | bool):
        return json.dumps(value, separators=(",", ":"))
    return value


def results_csv(rows: Sequence[Mapping[str, Any]], paths: Sequence[str]) -> str:
    """One line per row: point, experiment, the axis values (a column per path), learner, kind, runs, the chosen
    metric's n, mean, sd, ci95_low, ci95_high, then <metric>_<stat> for every final metric."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(
        ["point", "experiment_id", *paths, "learner", "kind", "runs", *STATS]
        + [f"{m}_{s}" for m in FINAL_METRICS for s in STATS]
    )
    for r in rows:
        values = [_cell(r["values"].get(p)) for p in paths]
        head = [r["point"], _cell(r["experiment_id"]), *values, r["learner"], r["kind"], r["runs"]]
        w.writerow(
            head + [_cell(r[s]) for s in STATS] + [_cell(r["metrics"][m][s]) for m in FINAL_METRICS for s in STATS]
        )
    return out.getvalue()
