"""The random driver: the paper's baseline, a random action at every time step (section 2).

Every path gets a uniformly random quality, so the chosen heading is uniform and the speed is that of the best
of 360 uniform draws (nearly full). It goes through the same navigation layer as every other policy, so its
curve is comparable with theirs.
"""

from __future__ import annotations

import numpy as np

from sim.native import policies as native
from sim.policy import PathQualityPolicy, PathState


class RandomPolicy(PathQualityPolicy):
    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self._q = np.zeros(360)

    def path_quality(self, state: PathState) -> np.ndarray:
        return self.rng.random(out=self._q)

    def native(self) -> native.NativeSpec | None:
        return native.uniform(self.rng) if type(self) is RandomPolicy else None
