"""A transfer report shows what cannot mean anything as such: episodes to a threshold when learning from scratch
is not shown, a saving whose interval is wider than the saving, and intervals over fewer than 3 runs."""

from __future__ import annotations

import numpy as np

from learners.analysis.transfer import Side, compare, describe


def side(objective: np.ndarray, before: int = 0) -> Side:
    runs, episodes = objective.shape
    return Side(objective=objective, time_s=np.ones((runs, episodes)), before_episodes=before,
                before_s=np.zeros(runs), wall_per_sim_s=np.full(runs, np.nan))  # fmt: skip


def test_a_learner_that_does_not_learn_has_no_episodes_to_a_threshold() -> None:
    rng = np.random.default_rng(0)
    flat = -10 + rng.normal(0, 1, (8, 100))  # the same level from its first episode to its last
    report = compare(side(flat.copy(), before=50), side(flat[:, ::-1].copy()))
    assert report["threshold"]["meaningful"] is False
    assert report["threshold"]["learning"]["ci95_low"] <= 0 <= report["threshold"]["learning"]["ci95_high"]
    assert any("learning from scratch is not shown" in w for w in report["warnings"])
    assert "episodes to threshold: not meaningful" in "\n".join(describe(report))


def test_a_learner_that_learns_has_a_threshold_and_a_shown_saving() -> None:
    rng = np.random.default_rng(1)
    episodes = np.arange(100)
    scratch = -50 + 45 * (1 - np.exp(-episodes / 20)) + rng.normal(0, 1, (8, 100))  # climbs from -50 to -5
    staged = -5 + rng.normal(0, 1, (8, 100))  # starts where scratch ends: the saving is large and sure
    report = compare(side(staged, before=20), side(scratch))
    assert report["threshold"]["meaningful"] is True
    saving = report["episodes_to_threshold"]["saving"]
    assert saving["difference"] > 0 and saving["meaningful"] is True
    assert not [w for w in report["warnings"] if "threshold" in w]
    assert "% less)" in "\n".join(describe(report))


def test_a_saving_wider_than_itself_is_no_saving_and_few_runs_are_said() -> None:
    rng = np.random.default_rng(0)
    climb = -50 + 45 * (1 - np.exp(-np.arange(60) / 10))
    scratch, staged = climb + rng.normal(0, 3, (2, 60)), climb + rng.normal(0, 3, (2, 60))  # the same learning
    report = compare(side(staged), side(scratch))
    assert report["threshold"]["meaningful"] is True
    saving = report["episodes_to_threshold"]["saving"]
    assert (saving["ci95_high"] - saving["ci95_low"]) / 2 > abs(saving["difference"]) and saving["meaningful"] is False
    assert "no saving shown" in "\n".join(describe(report))
    assert any(w.startswith("staged in the target world: 2 runs") for w in report["warnings"])
