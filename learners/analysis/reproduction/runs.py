"""An item's runs as arrays: per point and learner, each run's per-episode metrics, finals and network.

Read from the study directories that learners/analysis/study_runner.py writes (DIR/<item>/study.json and runs/). A run
not finished yet is left out, so a report can be written while the reproduction still trains; `Curves.n` says
how many runs a number rests on.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from learners.analysis.study_runner import PLAN_FILE, StudyPlan, run_key

METRICS = ("objective", "reached", "collision_time_s", "path_length_m", "time_s", "spl")


@dataclass
class Curves:
    """One learner at one point: `arrays[metric]` is runs x episodes (finished runs only, in run order)."""

    label: str
    kind: str
    arrays: dict[str, np.ndarray]
    finals: list[dict[str, Any]]
    networks: list[dict[str, Any] | None]
    evaluations: list[list[dict[str, Any]]]
    runs: list[int]  # the run index of each row
    planned: int = 0  # runs the plan asks for

    @property
    def n(self) -> int:
        return len(self.runs)

    @property
    def episodes(self) -> int:
        return self.arrays["objective"].shape[1] if self.n else 0

    def final(self, metric: str = "final_performance") -> list[float | None]:
        return [f.get(metric) for f in self.finals]


def best_network(curves: Curves) -> int:
    """The run whose network had the best final performance in training: chosen without looking at the lab."""
    finals = [f if f is not None and math.isfinite(f) else -math.inf for f in curves.final()]
    return int(np.argmax(finals))


@dataclass
class Point:
    index: int
    values: dict[str, Any]
    scenario: dict[str, Any]
    curves: dict[str, Curves] = field(default_factory=dict)  # by learner label


@dataclass
class StudyRuns:
    item: str
    name: str
    points: list[Point]

    def point(self, **values: Any) -> Point:
        """The point whose axis values end with these (`obstacles=20`, by the path's last part)."""
        for p in self.points:
            if all(any(path.split(".")[-1] == k and v == want for path, v in p.values.items())
                   for k, want in values.items()):  # fmt: skip
                return p
        raise KeyError(f"{self.item}: no point with {values}")

    @property
    def only(self) -> Point:
        return self.points[0]


def load(out: Path, item: str) -> StudyRuns | None:
    """The runs of `item` in the reproduction directory `out`, or None when it has not started."""
    d = out / item
    try:
        plan = StudyPlan.from_json(json.loads((d / PLAN_FILE).read_text()))
    except FileNotFoundError:
        return None
    points = []
    for p in plan.points:
        point = Point(p.index, p.values, p.scenario)
        for le in p.learners:
            rows, finals, networks, evaluations, runs = [], [], [], [], []
            for r in range(p.runs):
                f = d / "runs" / f"{run_key(p, le, r)}.json"
                try:
                    rec = json.loads(f.read_text())
                except (FileNotFoundError, json.JSONDecodeError):
                    continue
                pts = sorted(rec["points"], key=lambda pt: pt["episode"])
                rows.append([[float(pt.get(m) if pt.get(m) is not None else np.nan) for m in METRICS] for pt in pts])
                finals.append(rec["finals"])
                networks.append(rec.get("network"))
                evaluations.append(rec.get("evaluations", []))
                runs.append(r)
            if rows:
                cube = np.asarray(rows, dtype=float)  # runs x episodes x metrics
                arrays = {m: cube[:, :, k] for k, m in enumerate(METRICS)}
            else:
                arrays = {m: np.zeros((0, p.episodes)) for m in METRICS}
            point.curves[le.label] = Curves(le.label, le.kind, arrays, finals, networks, evaluations, runs, p.runs)
        points.append(point)
    return StudyRuns(item, plan.name, points)
