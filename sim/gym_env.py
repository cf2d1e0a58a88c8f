"""A Gymnasium environment over the same engine, so the whole RL ecosystem can drive evonav's robot.

Registered as ``evonav/Navigation-v0``: ``gymnasium.make("evonav/Navigation-v0", preset="dense")``.

- Observation: float32 array (360, 2); row i is path i (i degrees counter-clockwise from the robot's nose):
  column 0 the distance to the nearest object on that path in metres, in [0, sonar range]; column 1 the
  path's heading minus the vehicle-relative destination bearing in degrees, in [-180, 180).
- Action: float32 array (360,) in [0, 1], a quality for every path. The robot drives along the path of
  greatest quality at the speed the quality maps to (the paper's state/action contract, section 2.1).
- Reward: 0 on every step but the last; on the last, the episode objective R (equation 1), which is <= 0.
- Start: drawn from the scenario's start regions or poses by the generator seeded in ``reset(seed=...)``,
  random heading; noise level fixed per env (``noise_level``).
- End: terminated when the robot reaches the goal circle; truncated at the scenario's time limit (60 s).
  ``info`` on the last step holds the episode summary.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sim.episode import Simulator
from sim.policy import N_PATHS, PathState
from sim.presets import load_preset
from sim.scenario import Scenario

ENV_ID = "evonav/Navigation-v0"


class NavigationEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(
        self,
        preset: str = "no-obstacles",
        scenario: Scenario | dict | None = None,
        noise_level: float = 0.0,
    ) -> None:
        if scenario is None:
            scenario = load_preset(preset)
        elif isinstance(scenario, dict):
            scenario = Scenario.model_validate(scenario)
        self.sim = Simulator(scenario)
        self.noise_level = noise_level
        r = self.sim.platform.sonar.range_m
        low = np.tile(np.array([0.0, -180.0], np.float32), (N_PATHS, 1))
        high = np.tile(np.array([r, 180.0], np.float32), (N_PATHS, 1))
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.action_space = spaces.Box(0.0, 1.0, shape=(N_PATHS,), dtype=np.float32)
        self._obs = np.zeros((N_PATHS, 2), np.float32)

    def _observation(self, state: PathState) -> np.ndarray:
        self._obs[:, 0] = state.distance
        self._obs[:, 1] = state.heading_diff
        # float32 rounding can lift -180 + epsilon to exactly the bound or 180 - epsilon to 180
        np.clip(self._obs, self.observation_space.low, self.observation_space.high, out=self._obs)
        return self._obs.copy()

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        state = self.sim.reset(self.np_random, self.noise_level)
        return self._observation(state), {"start": self.sim.start.as_dict()}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        q = np.asarray(action, dtype=np.float64).reshape(N_PATHS)
        path = int(np.argmax(q))
        state = self.sim.step(path, float(np.clip(q[path], 0.0, 1.0)))
        obs = self._observation(state)
        if not self.sim.done:
            return obs, 0.0, False, False, {}
        result = self.sim.result()
        return obs, float(result.objective), result.reached, not result.reached, result.summary()


def register() -> None:
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="sim.gym_env:NavigationEnv")


register()
