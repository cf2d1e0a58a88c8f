"""Odometry and noise: exact without noise, a drift that grows with time and level with it, and the schedules."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from learners.algorithms.random_driver import RandomPolicy
from sim import GoalSeekingPolicy, NoiseSchedule, Simulator, load_preset

# -- schedules -------------------------------------------------------------------------------------------

PAPER_RAMP = {"kind": "ramp", "level": 0.05, "ramp_to": 0.10, "ramp_start": 900, "ramp_end": 1100}


@pytest.mark.parametrize(
    ("episode", "level"),
    [(0, 0.05), (1, 0.05), (899, 0.05), (900, 0.05), (950, 0.0625), (1000, 0.075), (1100, 0.10), (1500, 0.10)],
)
def test_the_papers_ramp(episode: int, level: float) -> None:
    assert NoiseSchedule(**PAPER_RAMP).level_at(episode) == pytest.approx(level, abs=1e-12)


def test_the_ramp_is_linear_and_monotone_between_its_ends() -> None:
    s = NoiseSchedule(**PAPER_RAMP)
    levels = np.array([s.level_at(k) for k in range(850, 1151)])
    assert np.all(np.diff(levels) >= 0)
    inside = np.arange(900, 1101)
    expected = 0.05 + (inside - 900) / 200 * 0.05
    np.testing.assert_allclose([s.level_at(int(k)) for k in inside], expected, atol=1e-12)


def test_a_ramp_can_go_down() -> None:
    s = NoiseSchedule(kind="ramp", level=0.2, ramp_to=0.0, ramp_start=10, ramp_end=20)
    assert s.level_at(5) == pytest.approx(0.2)
    assert s.level_at(15) == pytest.approx(0.1)
    assert s.level_at(25) == 0.0


@pytest.mark.parametrize("level", [0.0, 0.05, 0.3])
def test_a_constant_schedule_is_constant(level: float) -> None:
    # ramp_* are ignored for a constant schedule
    s = NoiseSchedule(kind="constant", level=level, ramp_to=0.9, ramp_start=5, ramp_end=10)
    assert {s.level_at(k) for k in (0, 1, 7, 10, 1000, 10**6)} == {level}


def test_the_default_schedule_is_no_noise() -> None:
    assert NoiseSchedule().level_at(0) == 0.0
    assert NoiseSchedule().level_at(5000) == 0.0


def test_the_dense_noise_preset_carries_the_papers_ramp() -> None:
    s = load_preset("dense-noise").noise
    assert s == NoiseSchedule(**PAPER_RAMP)
    assert [s.level_at(k) for k in (0, 900, 1000, 1100, 1999)] == pytest.approx([0.05, 0.05, 0.075, 0.10, 0.10])


@pytest.mark.parametrize(
    "bad",
    [
        {"kind": "ramp", "level": 0.05, "ramp_to": 0.1, "ramp_start": 900, "ramp_end": 900},
        {"kind": "ramp", "level": 0.05, "ramp_to": 0.1, "ramp_start": 900, "ramp_end": 100},
        {"level": -0.01},
        {"level": 1.01},
        {"kind": "ramp", "level": 0.05, "ramp_to": 2.0, "ramp_start": 0, "ramp_end": 10},
        {"ramp_start": -1},
        {"sigma": 0.1},
    ],
)
def test_bad_schedules_are_rejected(bad: dict) -> None:
    with pytest.raises(ValidationError):
        NoiseSchedule(**bad)


# -- odometry --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["dense", "lab", "fence"])
def test_without_noise_the_estimate_is_the_true_pose(name: str) -> None:
    sim = Simulator(load_preset(name))
    worst = 0.0
    for seed in range(6):
        policy = GoalSeekingPolicy() if seed % 2 else RandomPolicy(np.random.default_rng(seed))
        r = sim.run_episode(policy, np.random.default_rng(seed), record=True)
        t = r.trajectory
        worst = max(worst, float(np.abs(t.estimated_pose - t.true_pose).max()))
    assert worst <= 1e-9


def circling(scripted, path: int = 40):
    """Drive a tight circle for ever: the robot stays in open space and never reaches the destination."""
    return scripted(lambda _step: (path, 1.0))


def shuttling(scripted):
    """3 s straight ahead, then a half turn in place (1 s at 180 deg/s), and again: back and forth on a line."""
    return scripted(lambda step: (0, 1.0) if step % 40 < 30 else (180, 1.0))


def position_error(sim: Simulator, policy, level: float, seeds: range) -> np.ndarray:
    """|estimated - true| position per recorded pose, one row an episode."""
    rows = []
    for seed in seeds:
        r = sim.run_episode(policy, np.random.default_rng(seed), noise_level=level, record=True)
        assert not r.reached
        t = r.trajectory
        rows.append(np.hypot(*(t.estimated_pose[:, :2] - t.true_pose[:, :2]).T))
    return np.array(rows)


def test_odometry_drift_grows_with_time_and_with_noise_level(open_world, scripted) -> None:
    s = open_world((1.0, 2.5, 0.0), (4.5, 4.5), episode={"duration_s": 30.0})
    sim = Simulator(s)
    low = position_error(sim, shuttling(scripted), 0.02, range(12))
    high = position_error(sim, shuttling(scripted), 0.10, range(12))
    assert low.shape == high.shape == (12, 301)
    assert low[:, 0].max() == 0.0  # the start pose is known exactly
    for err in (low, high):
        first, second, third = (err[:, 1 + 100 * k : 101 + 100 * k].mean() for k in range(3))
        assert 0 < first < second < third
    assert high[:, 201:].mean() > 2 * low[:, 201:].mean()
    # A random walk: sizeable after 30 s at 10%, but not absurd.
    assert 0.02 < high[:, 300].mean() < 1.0


def test_heading_drift_grows_with_noise(open_world, scripted) -> None:
    s = open_world((2.0, 2.0, 0.0), (4.5, 4.5), episode={"duration_s": 20.0})
    sim = Simulator(s)
    final = {}
    for level in (0.0, 0.02, 0.1):
        errs = []
        for seed in range(12):
            r = sim.run_episode(circling(scripted), np.random.default_rng(seed), noise_level=level, record=True)
            t = r.trajectory
            errs.append(abs(t.estimated_pose[-1, 2] - t.true_pose[-1, 2]))
        final[level] = float(np.mean(errs))
    assert final[0.0] <= 1e-9
    assert 0 < final[0.02] < final[0.1]


def test_the_policy_sees_the_estimated_pose_not_the_true_one(open_world, scripted) -> None:
    s = open_world((2.0, 2.0, 0.0), (4.5, 4.5), episode={"duration_s": 20.0})
    sim = Simulator(s)
    state = sim.reset(np.random.default_rng(5), noise_level=0.2)
    sim.record()
    policy = circling(scripted)
    dist = []
    while not sim.done:
        path, q = policy.choose_path(state)
        state = sim.step(path, q)
        dist.append(state.destination_distance_m)
    t = sim.result().trajectory
    gx, gy = s.destination.x, s.destination.y
    from_estimate = np.hypot(gx - t.estimated_pose[1:, 0], gy - t.estimated_pose[1:, 1])
    from_truth = np.hypot(gx - t.true_pose[1:, 0], gy - t.true_pose[1:, 1])
    np.testing.assert_allclose(dist, from_estimate, rtol=0, atol=1e-12)
    assert np.abs(from_truth - from_estimate).max() > 0.01


def test_sonar_noise_is_relative_gaussian_and_a_standing_robot_does_not_drift(open_world, scripted) -> None:
    # Quality 0 on the nose path: speed 0, no turn. Noise on commands and odometry multiplies zero motion.
    s = open_world((1.0, 1.5, 30.0), (4.5, 4.5), episode={"duration_s": 30.0})
    sim = Simulator(s)
    clean = sim.run_episode(scripted(lambda _k: (0, 0.0)), np.random.default_rng(0), record=True).trajectory
    noisy = sim.run_episode(scripted(lambda _k: (0, 0.0)), np.random.default_rng(0), noise_level=0.1, record=True)
    t = noisy.trajectory
    assert np.all(t.true_pose == t.true_pose[0])
    assert np.all(t.estimated_pose == t.true_pose)
    assert noisy.path_length_m == 0.0
    truth = clean.sonar[0]
    assert np.all(clean.sonar == truth)  # without noise the readings repeat exactly
    assert np.all((t.sonar >= 0) & (t.sonar <= sim.platform.sonar.range_m))
    unclipped = truth < 2.0  # far from the 4 m range, so clipping at the range is negligible
    assert unclipped.sum() >= 3
    rel = t.sonar[:, unclipped] / truth[unclipped] - 1.0
    assert abs(rel.mean()) < 0.02
    assert rel.std() == pytest.approx(0.1, rel=0.15)
