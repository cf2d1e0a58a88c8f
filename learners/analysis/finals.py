"""What one run scores when it ends: one number per run for each quantity a study reports, over its final window.

One rule, used by `evonav train`, the service, the comparisons and the studies. The paper judges a learner by
where its learning curve ends; here that is the *final performance* of a run, the mean objective (equation 1)
over its final window: its last ceil(n / 10) episodes, at least one, episodes without a stored point left out,
and None (never NaN) when the window holds no value (learners/analysis/statistics.py states the rule and why).

The navigation metrics are summarised over the same episodes by the same rule, so they describe the same
converged behaviour:

- `final_performance`: mean objective (equation 1);
- `success_rate`: the fraction of those episodes that reached the destination;
- `collision_time_s`, `time_s`, `path_length_m`: their means;
- `spl`: mean success weighted by path length (sim/spl.py: the straight line as the shortest path);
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

from learners.analysis.statistics import final_mean

FINAL_PERFORMANCE = (
    "a run's mean objective (equation 1) over its last 10% of episodes (the last ceil(n / 10), at least 1, "
    "of its n episodes; episodes without a stored point are left out)"
)


def final_performance(objectives: Sequence[float] | np.ndarray) -> float | None:
    """A run's final performance from its objectives in episode order: the mean of its final window."""
    return final_mean(objectives)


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
class MetricDescription:
    """How a final metric is named, labelled and judged (a higher value better or worse)."""

    name: str
    label: str
    unit: str
    higher_is_better: bool


DESCRIPTIONS: dict[str, MetricDescription] = {
    m.name: m
    for m in (
        MetricDescription("final_performance", "final performance (equation 1)", "", True),
        MetricDescription("success_rate", "success rate", "", True),
        MetricDescription("collision_time_s", "collision time", "s", False),
        MetricDescription("time_s", "episode time", "s", False),
        MetricDescription("path_length_m", "path length", "m", False),
        MetricDescription("spl", "SPL (success weighted by path length)", "", True),
        MetricDescription("greedy_performance", "greedy evaluation: performance (equation 1)", "", True),
        MetricDescription("greedy_success_rate", "greedy evaluation: success rate", "", True),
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
