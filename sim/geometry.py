"""A world's static geometry and the sonar ring's, as plain arrays: what both episode engines are built from.

Nothing here needs compiled code, so building a world (and starting a worker process) does not load numba:
the reference engine's kernels (sim/sonar.py, sim/state.py) are imported only when it runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.platform import Platform, SonarRing
from sim.policy import N_PATHS
from sim.scenario import Circle, Scenario, Square


@dataclass(frozen=True, eq=False)
class ObstacleArrays:
    """A world's static geometry as plain arrays, the form the kernels take.

    circles: (Nc, 3) float64, columns x, y, radius.
    squares: (Ns, 4) float64, columns x_min, y_min, x_max, y_max (axis-aligned boxes).
    width, height: the walled arena is [0, width] x [0, height]; beyond its boundary is solid.

    The arrays are made read-only: one world is shared by every sonar and clearance query built
    on it.
    """

    circles: np.ndarray
    squares: np.ndarray
    width: float
    height: float

    def __post_init__(self) -> None:
        circles = _readonly_rows(self.circles, 3, "circles")
        squares = _readonly_rows(self.squares, 4, "squares")
        if np.any(circles[:, 2] <= 0):
            raise ValueError("circles: every radius must be > 0")
        if np.any(squares[:, 2] < squares[:, 0]) or np.any(squares[:, 3] < squares[:, 1]):
            raise ValueError("squares: need x_min <= x_max and y_min <= y_max")
        if not (self.width > 0 and self.height > 0):
            raise ValueError(f"arena must have width, height > 0, got {self.width} x {self.height}")
        object.__setattr__(self, "circles", circles)
        object.__setattr__(self, "squares", squares)
        object.__setattr__(self, "width", float(self.width))
        object.__setattr__(self, "height", float(self.height))


def _readonly_rows(values: np.ndarray, columns: int, name: str) -> np.ndarray:
    rows = np.array(values, dtype=np.float64).reshape(-1, columns)
    if not np.all(np.isfinite(rows)):
        raise ValueError(f"{name}: values must be finite")
    rows.setflags(write=False)
    return rows


def obstacle_arrays(scenario: Scenario) -> ObstacleArrays:
    """The scenario's obstacles and arena as arrays (squares are centred, side `side_m`)."""
    circles = [(o.x, o.y, o.radius_m) for o in scenario.obstacles if isinstance(o, Circle)]
    squares = [
        (o.x - o.side_m / 2, o.y - o.side_m / 2, o.x + o.side_m / 2, o.y + o.side_m / 2)
        for o in scenario.obstacles
        if isinstance(o, Square)
    ]
    return ObstacleArrays(
        circles=np.array(circles, dtype=np.float64).reshape(-1, 3),
        squares=np.array(squares, dtype=np.float64).reshape(-1, 4),
        width=scenario.arena.width_m,
        height=scenario.arena.height_m,
    )


def sonar_frame(ring: SonarRing) -> np.ndarray:
    """(6, n): each sonar's mount x, mount y and its cone's two unit edge rays (clockwise edge e1, then
    counter-clockwise edge e2) in the robot frame."""
    half = math.radians(ring.cone_deg) / 2
    frame = np.zeros((6, len(ring.sonars)))
    for i, sonar in enumerate(ring.sonars):
        a = math.radians(sonar.angle_deg)
        e1 = (math.cos(a - half), math.sin(a - half))
        e2 = (math.cos(a + half), math.sin(a + half))
        frame[:, i] = (sonar.x, sonar.y) + e1 + e2
    return frame


def path_sonars(platform: Platform) -> np.ndarray:
    """For each path, the index of the sonar whose axis is nearest in angle."""
    axes = np.array([s.angle_deg for s in platform.sonar.sonars])
    paths = np.arange(N_PATHS, dtype=np.float64)
    gap = np.abs((paths[:, None] - axes[None, :] + 180.0) % 360.0 - 180.0)
    return np.argmin(gap, axis=1).astype(np.int64)
