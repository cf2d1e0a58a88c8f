"""The simplest navigator there is: head for the destination, ignore the obstacles.

Quality falls off with the angle between a path and the destination bearing, P_direct of the paper's figure 2
on its own. It drives straight at the goal at full speed; collision recovery is what gets it around
obstacles. A baseline, and a policy the simulator can run without any learner.
"""

from __future__ import annotations

import numpy as np

from sim.native import policies as native
from sim.policy import PathQualityPolicy, PathState


class GoalSeekingPolicy(PathQualityPolicy):
    def __init__(self) -> None:
        self._q = np.zeros(360)

    def path_quality(self, state: PathState) -> np.ndarray:
        np.cos(np.radians(state.heading_diff), out=self._q)
        self._q += 1.0
        self._q *= 0.5
        return self._q

    def native(self) -> native.NativeSpec | None:
        return native.goal_seeking() if type(self) is GoalSeekingPolicy else None
