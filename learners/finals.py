"""What one run scores when it ends: one number per run for each quantity a study reports.

The paper's final performance is a run's mean objective over its last 10% of episodes (learners/metrics.py has
the rule: the last ceil(n / 10), NaN left out, None when empty); the navigation metrics are summarised over the
same episodes by the same rule, so they describe the same converged behaviour:

- `final_performance`: mean objective (equation 1);
- `success_rate`: the fraction of those episodes that reached the destination;
- `collision_time_s`, `time_s`, `path_length_m`: their means;
- `spl`: mean success weighted by path length (sim/metrics.py: the straight line as the shortest path);
- `greedy_performance`, `greedy_success_rate`: the run's last greedy evaluation (its best policy driven from the
  fixed evaluation starts after the last episode): mean objective and the fraction of starts reached.

The service stores these per run when it finishes (runs.final_metrics) and the `evonav study` command computes
them from its run files; both with this module, so their numbers agree.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from learners.metrics import final_mean

EPISODE_FINALS = {
    "final_performance": "objective",
    "success_rate": "reached",
    "collision_time_s": "collision_time_s",
    "time_s": "time_s",
    "path_length_m": "path_length_m",
    "spl": "spl",
}
GREEDY_FINALS = ("greedy_performance", "greedy_success_rate")
FINAL_METRICS = (*EPISODE_FINALS, *GREEDY_FINALS)


@dataclass(frozen=True)
class FinalMetric:
    name: str
    label: str
    unit: str
    higher_is_better: bool


DESCRIPTIONS: dict[str, FinalMetric] = {
    m.name: m
    for m in (
        FinalMetric("final_performance", "final performance (equation 1)", "", True),
        FinalMetric("success_rate", "success rate", "", True),
        FinalMetric("collision_time_s", "collision time", "s", False),
        FinalMetric("time_s", "episode time", "s", False),
        FinalMetric("path_length_m", "path length", "m", False),
        FinalMetric("spl", "SPL (success weighted by path length)", "", True),
        FinalMetric("greedy_performance", "greedy evaluation: performance (equation 1)", "", True),
        FinalMetric("greedy_success_rate", "greedy evaluation: success rate", "", True),
    )
}


def final_metrics(
    curves: Mapping[str, np.ndarray], last_evaluation: tuple[float, float] | None
) -> dict[str, float | None]:
    """A finished run's finals from its per-episode values by metric (index: episode; NaN: no value) and its last
    greedy evaluation (mean objective, fraction reached), None without one. A metric the run did not record (SPL
    in runs stored before it existed) is None."""
    out: dict[str, float | None] = {}
    for name, metric in EPISODE_FINALS.items():
        values = curves.get(metric)
        if values is None or values.size == 0:
            out[name] = None
            continue
        out[name] = final_mean(values)
    greedy, reached = last_evaluation if last_evaluation is not None else (None, None)
    out["greedy_performance"] = _finite_or_none(greedy)
    out["greedy_success_rate"] = _finite_or_none(reached)
    return out


def final_metrics_of_points(
    points: Sequence[Mapping[str, float]], evaluations: Sequence[Mapping[str, float]]
) -> dict[str, float | None]:
    """The same from a run's curve points ({"episode", "objective", ...}) and evaluation points, as the
    command line keeps them."""
    n = 1 + max((int(p["episode"]) for p in points), default=-1)
    curves = {}
    for metric in set(EPISODE_FINALS.values()):
        values = np.full(n, np.nan)
        for p in points:
            if metric in p:
                values[int(p["episode"])] = float(p[metric])
        curves[metric] = values
    last = max(evaluations, key=lambda e: e["episode"], default=None)
    return final_metrics(curves, None if last is None else (last["objective_mean"], last["reached_fraction"]))


def _finite_or_none(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)
