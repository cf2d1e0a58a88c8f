"""The Gymnasium environment: passes gymnasium's checker, rewards equation 1 at the end, seeds reproducibly."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sim.gym_env  # noqa: F401 - registers evonav/Navigation-v0
from sim import Simulator, Start, load_preset
from sim.gym_env import ENV_ID, NavigationEnv
from sim.policy import PathQualityPolicy

SUMMARY_KEYS = {"reached", "steps", "time_s", "path_length_m", "collision_time_s", "objective", "start", "end"}


def goal_seeking_action(obs: np.ndarray) -> np.ndarray:
    """P_direct from the observation's heading column, as float32 like any agent's action."""
    return ((1.0 + np.cos(np.radians(obs[:, 1]))) / 2.0).astype(np.float32)


class ObservationGoalSeeking(PathQualityPolicy):
    """The same choice from the simulator's own state, going through the env's float32 observation."""

    def path_quality(self, state):
        heading = np.clip(state.heading_diff.astype(np.float32), -180.0, 180.0)
        return goal_seeking_action(np.column_stack([state.distance.astype(np.float32), heading])).astype(np.float64)


@pytest.mark.parametrize("preset", ["no-obstacles", "dense", "lab"])
def test_gymnasium_env_checker_passes(preset: str) -> None:
    check_env(NavigationEnv(preset=preset), skip_render_check=True)


def test_gymnasium_make_builds_the_env() -> None:
    env = gym.make(ENV_ID, preset="dense")
    assert ENV_ID == "evonav/Navigation-v0"
    assert env.unwrapped.sim.scenario.name == "dense"
    obs, info = env.reset(seed=1)
    assert obs.shape == (360, 2) and obs.dtype == np.float32
    assert env.observation_space.contains(obs)
    assert env.action_space.shape == (360,)
    assert set(info["start"]) >= {"x", "y", "heading_deg"}
    obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs)
    assert reward == 0.0 and not terminated and not truncated
    env.close()


def test_gymnasium_make_by_module_path_needs_no_prior_import() -> None:
    # gymnasium >= 1.0 loads no entry-point plugins; "module:id" imports the module that registers the env.
    code = (
        "import gymnasium as gym\n"
        "env = gym.make('sim.gym_env:evonav/Navigation-v0', preset='fence')\n"
        "print(env.unwrapped.sim.scenario.name)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "fence"


def play(env: NavigationEnv, seed: int, act) -> tuple[list[float], bool, bool, dict, int]:
    obs, _ = env.reset(seed=seed)
    rewards = []
    while True:
        obs, reward, terminated, truncated, info = env.step(act(obs))
        assert env.observation_space.contains(obs)
        rewards.append(reward)
        if terminated or truncated:
            return rewards, terminated, truncated, info, len(rewards)


@pytest.mark.parametrize(("preset", "seed"), [("no-obstacles", 0), ("dense", 3), ("lab", 2)])
def test_reward_is_zero_until_the_end_then_the_episode_objective(preset: str, seed: int) -> None:
    env = NavigationEnv(preset=preset)
    _, first_info = env.reset(seed=seed)
    rewards, terminated, truncated, info, steps = play(env, seed, goal_seeking_action)
    assert all(r == 0.0 for r in rewards[:-1])
    assert terminated != truncated
    assert terminated == info["reached"]
    assert steps == info["steps"]
    assert set(info) >= SUMMARY_KEYS
    assert rewards[-1] == info["objective"]
    assert rewards[-1] <= 0.0
    # The same episode driven through the simulator directly, from the same start, scores the same.
    start = Start(**first_info["start"])
    direct = Simulator(load_preset(preset)).run_episode(ObservationGoalSeeking(), np.random.default_rng(0), start=start)
    assert direct.steps == steps
    assert direct.objective == rewards[-1]


def test_an_episode_that_never_arrives_is_truncated_at_the_time_limit() -> None:
    env = NavigationEnv(preset="no-obstacles")
    behind = np.zeros(360, np.float32)
    behind[180] = 1.0  # always the path behind: turn in place for ever
    rewards, terminated, truncated, info, steps = play(env, 0, lambda _obs: behind)
    assert truncated and not terminated
    assert steps == 600
    assert not info["reached"]
    # Turning in place: d_actual = d_best and t_actual = t_epi + remaining / v_max, so R = -beta t_epi.
    assert rewards[-1] == pytest.approx(-0.5 * 60.0, abs=1e-9)


def test_reset_with_the_same_seed_gives_the_same_first_observation() -> None:
    env = NavigationEnv(preset="dense")
    a, info_a = env.reset(seed=11)
    env.step(env.action_space.sample())
    b, info_b = env.reset(seed=11)
    assert np.array_equal(a, b)
    assert info_a == info_b
    c, info_c = env.reset(seed=12)
    assert info_c != info_a
    assert not np.array_equal(a, c)
    # and a second env agrees, including on the unseeded resets that follow
    other = NavigationEnv(preset="dense")
    o, _ = other.reset(seed=11)
    assert np.array_equal(o, a)
    env.reset(seed=11)
    assert np.array_equal(env.reset()[0], other.reset()[0])


def test_same_seed_same_actions_give_the_same_episode() -> None:
    runs = [play(NavigationEnv(preset="fence", noise_level=0.05), 4, goal_seeking_action) for _ in range(2)]
    assert runs[0][0] == runs[1][0]
    assert runs[0][3] == runs[1][3]


def test_noise_level_reaches_the_observation() -> None:
    clean, _ = NavigationEnv(preset="dense").reset(seed=5)
    noisy, _ = NavigationEnv(preset="dense", noise_level=0.1).reset(seed=5)
    # the start is the same (drawn first), the sonar distances are not
    assert np.array_equal(clean[:, 1], noisy[:, 1])
    assert not np.array_equal(clean[:, 0], noisy[:, 0])


def test_observation_columns_are_the_path_state() -> None:
    env = NavigationEnv(preset="no-obstacles")
    obs, info = env.reset(seed=2)
    state = env.sim.states.state
    np.testing.assert_allclose(obs[:, 0], state.distance, rtol=1e-6)
    np.testing.assert_allclose(obs[:, 1], state.heading_diff, atol=1e-4)
    # path 0 is the nose: its heading difference is minus the destination bearing
    assert obs[0, 1] == pytest.approx(-state.destination_bearing_deg, abs=1e-4)
    assert np.all(obs[:, 0] <= env.sim.platform.sonar.range_m)


def test_env_takes_a_scenario_dict() -> None:
    data = load_preset("fence").model_dump()
    env = NavigationEnv(scenario=data)
    assert env.sim.scenario == load_preset("fence")
