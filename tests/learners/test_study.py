"""The study model (learners/analysis/study.py): paths into an experiment's body, the points as the axes' product, their
names; and a run's final metrics (learners/analysis/finals.py)."""

from __future__ import annotations

import numpy as np
import pytest

from learners.analysis.finals import final_metrics, final_metrics_of_points
from learners.analysis.study import (
    Axis,
    PathError,
    apply,
    locate,
    point_at,
    point_body,
    point_count,
    point_name,
    point_values,
)
from sim.spl import spl

BASE = {
    "scenario": {"preset": "density"},
    "learners": [{"kind": "rule-based"}, {"kind": "neuroevolution", "label": "ne.v2", "params": {"epsilon": 0.1}}],
    "episodes": 100,
    "runs": 2,
}


def test_paths_address_learners_by_label_even_with_dots() -> None:
    assert locate(BASE, "learners.ne.v2.params.epsilon") == ("learners", 1, "params", "epsilon")
    assert locate(BASE, "learners.rule-based") == ("learners", 0)
    body = apply(BASE, "learners.ne.v2.params.epsilon", 0.3)
    assert body["learners"][1]["params"] == {"epsilon": 0.3}
    assert BASE["learners"][1]["params"] == {"epsilon": 0.1}  # the base is left alone
    with pytest.raises(PathError, match="no learner is labelled 'nope'; allowed: learners.rule-based, learners.ne.v2"):
        locate(BASE, "learners.nope.params.epsilon")


def test_a_scenario_change_makes_the_objects_on_its_way() -> None:
    body = apply(BASE, "scenario.noise.level", 0.2)
    assert body["scenario"] == {"preset": "density", "noise": {"level": 0.2}}
    body = apply(BASE, "learners.rule-based.params.x", 1)  # a learner without params gets them
    assert body["learners"][0]["params"] == {"x": 1}
    with pytest.raises(PathError, match="scenario.preset is a value"):
        apply(BASE, "scenario.preset.x", 1)


def test_points_are_the_product_with_the_last_axis_fastest() -> None:
    axes = [Axis("scenario.parameters.obstacles", [0, 5]), Axis("scenario.noise.level", [0.0, 0.1, 0.2])]
    points = point_values(axes)
    assert point_count(axes) == len(points) == 6
    assert points[:4] == [
        {"scenario.parameters.obstacles": 0, "scenario.noise.level": 0.0},
        {"scenario.parameters.obstacles": 0, "scenario.noise.level": 0.1},
        {"scenario.parameters.obstacles": 0, "scenario.noise.level": 0.2},
        {"scenario.parameters.obstacles": 5, "scenario.noise.level": 0.0},
    ]
    assert [point_at(axes, k) for k in range(6)] == points
    body = point_body(BASE, points[4])
    assert body["scenario"] == {"preset": "density", "parameters": {"obstacles": 5}, "noise": {"level": 0.1}}


def test_point_names_are_short_and_bounded() -> None:
    values = {"scenario.parameters.obstacles": 5, "learners.ne.v2.params.epsilon": 0.1, "scenario.platform": "lab"}
    assert point_name("sweep", values) == "sweep · obstacles=5, ne.v2.epsilon=0.1, platform=lab"
    assert len(point_name("x" * 300, values)) == 200


def test_spl_weights_success_by_the_detour() -> None:
    assert spl(True, 3.0, 4.0) == 0.75
    assert spl(True, 3.0, 2.5) == 1.0  # a path "shorter" than the straight line (the goal's edge) counts as 1
    assert spl(False, 3.0, 3.0) == 0.0
    assert spl(True, 0.0, 1.0) == 1.0  # started inside the goal circle


def test_final_metrics_average_the_last_tenth_of_episodes() -> None:
    n = 100
    objective = np.arange(n, dtype=float)
    reached = (np.arange(n) % 2).astype(float)
    curves = {"objective": objective, "reached": reached, "collision_time_s": np.ones(n), "time_s": np.full(n, 3.0),
              "path_length_m": np.full(n, 2.0), "spl": np.full(n, np.nan)}  # fmt: skip
    f = final_metrics(curves, (-1.5, 0.8))
    assert f["final_performance"] == pytest.approx(np.mean(objective[90:]))  # the last ceil(n / 10)
    assert f["success_rate"] == 0.5 and f["collision_time_s"] == 1.0
    assert f["spl"] is None  # a metric the run did not record
    assert (f["greedy_performance"], f["greedy_success_rate"]) == (-1.5, 0.8)
    points = [{"episode": e, "objective": float(e), "reached": e % 2} for e in range(n)]
    evaluations = [{"episode": 50, "objective_mean": -9.0, "reached_fraction": 0.1},
                   {"episode": 100, "objective_mean": -2.0, "reached_fraction": 0.7}]  # fmt: skip
    g = final_metrics_of_points(points, evaluations)
    assert g["final_performance"] == f["final_performance"] and g["greedy_performance"] == -2.0
