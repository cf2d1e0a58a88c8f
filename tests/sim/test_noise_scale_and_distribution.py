"""Relative or absolute noise, and its distribution (`noise.relative`, `noise.distribution`, sim/noise.py): each
draws what it says, and the two engines agree on every combination bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from learners.algorithms.mlp import MLPArchitecture, MLPPolicy
from learners.algorithms.rule_based import RuleBasedPolicy
from sim import NoiseSchedule, Simulator, load_preset, native
from sim.noise import SQRT3

LEVEL = 0.05


def standing(open_world, scripted, **noise):
    """A robot told to stand still (quality 0 on the nose path) in open space for 30 s, with no noise on its
    commands (absolute noise on them would move it): the sonar's true readings repeat every step, so the
    measured ones are their noise."""
    noise = {"actuators": 0.0, **noise}
    s = open_world((1.0, 1.5, 30.0), (4.5, 4.5), episode={"duration_s": 30.0}, noise=noise)
    sim = Simulator(s)
    policy = scripted(lambda _k: (0, 0.0))
    truth = sim.run_episode(policy, np.random.default_rng(0), record=True).trajectory.sonar[0]
    noisy = [sim.run_episode(policy, np.random.default_rng(s), noise_level=LEVEL, record=True) for s in range(4)]
    return sim, truth, [r.trajectory for r in noisy]


def test_the_defaults_are_relative_and_gaussian() -> None:
    n = NoiseSchedule()
    assert (n.relative, n.distribution) == (True, "gaussian")
    with pytest.raises(ValidationError, match="distribution"):
        NoiseSchedule(distribution="cauchy")
    with pytest.raises(ValidationError, match="relative=false is defined for dead-reckoned odometry only"):
        NoiseSchedule(relative=False, odometry_accumulates=False)


def test_relative_sonar_noise_grows_with_the_reading_and_absolute_does_not(open_world, scripted) -> None:
    for relative in (True, False):
        sim, truth, runs = standing(open_world, scripted, relative=relative)
        inside = (truth > 0.8) & (truth < 2.5)  # clipping at 0 and at the 4 m range is negligible here
        assert inside.sum() >= 2
        err = np.concatenate([t.sonar[:, inside] - truth[inside] for t in runs])
        sd = err.std(axis=0)
        expected = LEVEL * (truth[inside] if relative else sim.platform.sonar.range_m)
        np.testing.assert_allclose(sd, expected, rtol=0.1)


def test_with_absolute_noise_a_standing_robots_odometry_drifts_and_its_commands_move_it(open_world, scripted) -> None:
    # Relative noise multiplies zero motion (tests/sim/test_odometry_noise.py); absolute noise does not.
    _, _, relative = standing(open_world, scripted)
    _, _, absolute = standing(open_world, scripted, relative=False)
    for t in relative + absolute:
        assert np.all(t.true_pose == t.true_pose[0])
    assert all(np.array_equal(t.estimated_pose, t.true_pose) for t in relative)
    drift = [np.hypot(*(t.estimated_pose[-1, :2] - t.true_pose[-1, :2])) for t in absolute]
    assert min(drift) > 0.005
    _, _, pushed = standing(open_world, scripted, relative=False, actuators=1.0)
    assert all(np.abs(t.true_pose[-1] - t.true_pose[0]).max() > 0.005 for t in pushed)


def test_uniform_noise_has_the_same_spread_within_its_bounds(open_world, scripted) -> None:
    spread = {}
    for distribution in ("gaussian", "uniform"):
        _, truth, runs = standing(open_world, scripted, distribution=distribution)
        inside = (truth > 0.8) & (truth < 2.5)
        rel = np.concatenate([(t.sonar[:, inside] / truth[inside] - 1.0).ravel() for t in runs])
        assert rel.std() == pytest.approx(LEVEL, rel=0.1)
        spread[distribution] = np.abs(rel).max()
    assert spread["uniform"] <= SQRT3 * LEVEL * (1 + 1e-12)
    assert spread["gaussian"] > SQRT3 * LEVEL


MODELS = [
    {"relative": False},
    {"distribution": "uniform"},
    {"relative": False, "distribution": "uniform", "sonar": 0.5, "actuators": 2.0},
    {"odometry_accumulates": False, "distribution": "uniform"},
]


@pytest.mark.skipif(not native.available(), reason="native engine not built")
@pytest.mark.parametrize("model", MODELS, ids=lambda m: ",".join(f"{k}={v}" for k, v in m.items()))
@pytest.mark.parametrize("name", ["dense", "lab"])
def test_both_engines_agree_bit_for_bit_under_every_scale_and_distribution(name: str, model: dict) -> None:
    scenario = load_preset(name, {"noise": model})
    arch = MLPArchitecture()
    net = MLPPolicy(arch, np.random.default_rng(3).normal(0.0, 1.0, arch.n_params))
    ref, nat = Simulator(scenario, engine="reference"), Simulator(scenario, engine="native")
    for policy in (RuleBasedPolicy(), net):
        for level in (0.05, 0.3):
            for seed in range(2):
                a = ref.run_episode(policy, np.random.default_rng(seed), noise_level=level, record=True)
                b = nat.run_episode(policy, np.random.default_rng(seed), noise_level=level, record=True)
                assert (a.objective, a.steps, a.end, a.path_length_m) == (b.objective, b.steps, b.end, b.path_length_m)
                for field in ("true_pose", "estimated_pose", "sonar"):
                    assert np.array_equal(getattr(a.trajectory, field), getattr(b.trajectory, field)), field
