"""Where an episode starts: a uniform draw over the scenario's start regions, or one of its fixed poses."""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sim.geometry import ObstacleArrays
from sim.scenario import START_MARGIN_M, Scenario

MAX_TRIES = 10_000


@dataclass(frozen=True, slots=True)
class Start:
    x: float
    y: float
    heading_deg: float
    label: str = ""

    def as_dict(self) -> dict:
        return {"x": self.x, "y": self.y, "heading_deg": self.heading_deg, "label": self.label}


class StartSampler:
    """`clearance(x, y)`: sim.sonar.nearest_clearance of this world (the native engine's, which is the same
    number, spares loading the reference's numba kernels); None: the reference's."""

    def __init__(
        self,
        scenario: Scenario,
        obstacles: ObstacleArrays,
        reach: float,
        clearance: Callable[[float, float], float] | None = None,
    ) -> None:
        if clearance is None:
            from sim.sonar import nearest_clearance

            def clearance(x: float, y: float) -> float:
                return nearest_clearance(obstacles, x, y)

        self.clearance = clearance
        self.regions = scenario.starts.regions
        self.poses = scenario.starts.poses
        self.obstacles = obstacles
        self.needed = reach + START_MARGIN_M
        areas = np.array([r.area for r in self.regions], dtype=np.float64)
        self.weights = areas / areas.sum() if self.regions and areas.sum() > 0 else None
        self._cdf = _choice_cdf(self.weights) if self.weights is not None else None
        self.positions: list[tuple[float, float]] | None = None
        if self.regions and scenario.starts.count is not None:
            layout = np.random.default_rng(scenario.starts.layout_seed)
            drawn = (self._draw(layout) for _ in range(scenario.starts.count))
            self.positions = [(s.x, s.y) for s in drawn]

    def labels(self) -> list[str]:
        return [p.label for p in self.poses]

    def pose(self, label: str, rng: np.random.Generator) -> Start:
        """The fixed start `label` (A-E in the lab); its heading drawn when the pose has none."""
        for p in self.poses:
            if p.label == label:
                h = p.heading_deg if p.heading_deg is not None else float(rng.uniform(-180.0, 180.0))
                return Start(p.x, p.y, h, p.label)
        raise ValueError(f"unknown start {label!r}; allowed: {', '.join(self.labels()) or 'none'}")

    def sample(self, rng: np.random.Generator) -> Start:
        if self.poses:
            return self.pose(self.poses[int(rng.integers(len(self.poses)))].label, rng)
        if self.positions is not None:
            x, y = self.positions[int(rng.integers(len(self.positions)))]
            return Start(x, y, float(rng.uniform(-180.0, 180.0)))
        return self._draw(rng)

    def _region(self, rng: np.random.Generator) -> int:
        """rng.choice(len(self.regions), p=self.weights), the same draw and the same index (see _choice_cdf)."""
        if self._cdf is None:
            return int(rng.choice(len(self.regions), p=self.weights))
        return bisect_right(self._cdf, rng.random())

    def _draw(self, rng: np.random.Generator) -> Start:
        for _ in range(MAX_TRIES):
            r = self.regions[self._region(rng)]
            x = float(rng.uniform(r.x_min, r.x_max))
            y = float(rng.uniform(r.y_min, r.y_max))
            if self.clearance(x, y) >= self.needed:
                return Start(x, y, float(rng.uniform(-180.0, 180.0)))
        # Scenario validation checks each region has room, so only a sliver of room gets here.
        raise ValueError(f"starts.regions: no free start position found in {MAX_TRIES} draws")


def _choice_cdf(weights: np.ndarray) -> list[float] | None:
    """The cumulative distribution Generator.choice(n, p=weights) builds on every call, built once.

    choice(n, p=p) with no size draws one rng.random() and returns the number of cdf entries at or below it
    (cdf = p.cumsum(); cdf /= cdf[-1]; cdf.searchsorted(u, side="right")), after checks of p that draw
    nothing; bisect_right on the same cdf gives the same index from the same draw, without the call's some
    20 us of checks. None (keep calling choice) for weights choice would refuse.
    """
    if weights.ndim != 1 or not np.all(weights >= 0) or abs(float(weights.sum()) - 1.0) > 1e-8:
        return None
    cdf = weights.cumsum()
    cdf /= cdf[-1]
    return cdf.tolist()
