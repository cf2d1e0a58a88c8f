"""The two odometry noise models: dead reckoning, whose error builds up, and a pose read afresh each step, whose
error does not (`noise.odometry_accumulates`, sim/odometry.py). Each changes the estimate only, on both engines."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from learners.algorithms.mlp import MLPArchitecture, MLPPolicy
from learners.algorithms.rule_based import RuleBasedPolicy
from sim import NoiseSchedule, Simulator, load_preset, native

ENGINES = ["reference"] + (["native"] if native.available() else [])
READ = {"noise": {"odometry_accumulates": False}}


def shuttling(scripted):
    """3 s straight ahead, then a half turn in place, and again: back and forth on a line, never arriving."""
    return scripted(lambda step: (0, 1.0) if step % 40 < 30 else (180, 1.0))


def trajectories(sim: Simulator, policy, level: float, seeds) -> list:
    return [sim.run_episode(policy, np.random.default_rng(s), noise_level=level, record=True).trajectory for s in seeds]


def position_error(t) -> np.ndarray:
    return np.hypot(*(t.estimated_pose[:, :2] - t.true_pose[:, :2]).T)


def test_the_default_is_dead_reckoning() -> None:
    assert NoiseSchedule().odometry_accumulates is True
    assert load_preset("dense-noise").noise.odometry_accumulates is True
    with pytest.raises(ValidationError, match="odometry_accumulates"):
        NoiseSchedule(odometry_accumulates="sometimes")


@pytest.mark.parametrize("engine", ENGINES)
def test_read_afresh_the_estimate_is_exact_without_noise(engine: str) -> None:
    sim = Simulator(load_preset("dense", READ), engine=engine)
    for t in trajectories(sim, RuleBasedPolicy(), 0.0, range(3)):
        assert np.array_equal(t.estimated_pose, t.true_pose)


def test_the_model_changes_the_estimate_only(open_world, scripted) -> None:
    # A scripted driver ignores what it sees, so both models drive the same true path from the same draws.
    world = {"episode": {"duration_s": 30.0}}
    reckoning = Simulator(open_world((1.0, 2.5, 0.0), (4.5, 4.5), **world))
    reading = Simulator(open_world((1.0, 2.5, 0.0), (4.5, 4.5), **world, **READ))
    for a, b in zip(
        trajectories(reckoning, shuttling(scripted), 0.1, range(4)),
        trajectories(reading, shuttling(scripted), 0.1, range(4)),
        strict=True,
    ):
        assert np.array_equal(a.true_pose, b.true_pose)
        assert np.array_equal(a.sonar, b.sonar)
        assert not np.array_equal(a.estimated_pose, b.estimated_pose)


def test_read_afresh_the_error_does_not_build_up(open_world, scripted) -> None:
    world = {"episode": {"duration_s": 30.0}}
    thirds = {}
    for name, extra in (("reckoning", {}), ("reading", READ)):
        sim = Simulator(open_world((1.0, 2.5, 0.0), (4.5, 4.5), **world, **extra))
        err = np.array([position_error(t) for t in trajectories(sim, shuttling(scripted), 0.1, range(12))])
        thirds[name] = [err[:, 1 + 100 * k : 101 + 100 * k].mean() for k in range(3)]
    first, _, third = thirds["reckoning"]
    assert third > 2 * first  # a random walk
    first, second, third = thirds["reading"]
    assert first > 0 and max(first, second, third) < 1.5 * min(first, second, third)  # as large early as late


def test_read_afresh_the_destination_carries_relative_errors_of_the_level(open_world, scripted) -> None:
    """The policy's destination distance and bearing are the true ones x (1 + level x N(0, 1)), afresh each step."""
    s = open_world((1.0, 2.5, 0.0), (4.5, 4.5), episode={"duration_s": 30.0}, **READ)
    sim = Simulator(s)
    gx, gy = s.destination.x, s.destination.y
    level = 0.1
    d_ratio, b_ratio = [], []
    for t in trajectories(sim, shuttling(scripted), level, range(8)):
        true, est = t.true_pose[1:], t.estimated_pose[1:]
        d_true = np.hypot(gx - true[:, 0], gy - true[:, 1])
        d_est = np.hypot(gx - est[:, 0], gy - est[:, 1])
        d_ratio.append(d_est / d_true - 1.0)
        b_true = np.angle(np.exp(1j * (np.arctan2(gy - true[:, 1], gx - true[:, 0]) - true[:, 2])))
        b_est = np.angle(np.exp(1j * (np.arctan2(gy - est[:, 1], gx - est[:, 0]) - est[:, 2])))
        # A relative error of a bearing near 0 is a tiny angle, and one near +-180 degrees wraps round: judged
        # in between.
        wide = (np.abs(b_true) > 0.3) & (np.abs(b_true) < np.pi - 0.6)
        b_ratio.append(b_est[wide] / b_true[wide] - 1.0)
    d, b = np.concatenate(d_ratio), np.concatenate(b_ratio)
    assert len(d) > 2000 and len(b) > 500
    for e in (d, b):
        assert abs(e.mean()) < 0.01
        assert e.std() == pytest.approx(level, rel=0.1)
    # afresh each step: one step's error says nothing of the next
    assert abs(np.corrcoef(d[:-1], d[1:])[0, 1]) < 0.1


@pytest.mark.skipif(not native.available(), reason="native engine not built")
@pytest.mark.parametrize("name", ["dense", "lab", "fence"])
def test_both_engines_agree_bit_for_bit_when_the_pose_is_read_afresh(name: str) -> None:
    scenario = load_preset(name, {"noise": {"odometry_accumulates": False, "odometry": 2.0}})
    arch = MLPArchitecture()
    net = MLPPolicy(arch, np.random.default_rng(3).normal(0.0, 1.0, arch.n_params))
    for policy in (RuleBasedPolicy(), net):
        for level in (0.0, 0.05, 0.3):
            ref = Simulator(scenario, engine="reference")
            nat = Simulator(scenario, engine="native")
            for seed in range(3):
                a = ref.run_episode(policy, np.random.default_rng(seed), noise_level=level, record=True)
                b = nat.run_episode(policy, np.random.default_rng(seed), noise_level=level, record=True)
                assert (a.objective, a.steps, a.end, a.path_length_m) == (b.objective, b.steps, b.end, b.path_length_m)
                assert np.array_equal(a.trajectory.estimated_pose, b.trajectory.estimated_pose)
                assert np.array_equal(a.trajectory.true_pose, b.trajectory.true_pose)
