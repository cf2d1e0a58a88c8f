"""A scenario: the world an experiment runs in, as one validated, JSON-serialisable model.

Arena, obstacles, destination, where episodes start, which platform drives, the episode's clock, the
objective's weights, the path-quality-to-speed map and the noise schedule. Every default here is a
default of the paper or of the design notes (docs/simulator.md says which).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from sim.noise import NoiseSchedule
from sim.objective import ObjectiveWeights
from sim.platform import PLATFORMS, Platform, SpeedMap, get_platform

# A start leaves this much free space around the body, so that the first step is not already a collision.
START_MARGIN_M = 0.05

Metres = Annotated[float, Field(ge=0, le=100)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Arena(_Model):
    """A walled rectangle with its lower-left corner at the origin."""

    width_m: float = Field(5.0, gt=0, le=100)
    height_m: float = Field(5.0, gt=0, le=100)


class Circle(_Model):
    shape: Literal["circle"] = "circle"
    x: Metres
    y: Metres
    radius_m: float = Field(gt=0, le=10)

    def clearance(self, x: float, y: float) -> float:
        return math.hypot(x - self.x, y - self.y) - self.radius_m


class Square(_Model):
    """An axis-aligned square obstacle (the lab's 14-inch boxes), centred at (x, y)."""

    shape: Literal["square"] = "square"
    x: Metres
    y: Metres
    side_m: float = Field(gt=0, le=10)

    def clearance(self, x: float, y: float) -> float:
        h = self.side_m / 2
        dx = abs(x - self.x) - h
        dy = abs(y - self.y) - h
        outside = math.hypot(max(dx, 0.0), max(dy, 0.0))
        return outside + min(max(dx, dy), 0.0)

    def corners(self) -> list[tuple[float, float]]:
        h = self.side_m / 2
        x, y = self.x, self.y
        return [(x - h, y - h), (x + h, y - h), (x + h, y + h), (x - h, y + h)]


Obstacle = Annotated[Circle | Square, Field(discriminator="shape")]


class Point(_Model):
    x: Metres
    y: Metres


class Rect(_Model):
    """An axis-aligned region, [x_min, x_max] x [y_min, y_max]."""

    x_min: Metres
    y_min: Metres
    x_max: Metres
    y_max: Metres

    @model_validator(mode="after")
    def _ordered(self) -> Rect:
        if self.x_max < self.x_min or self.y_max < self.y_min:
            raise ValueError("a region needs x_min <= x_max and y_min <= y_max")
        return self

    @property
    def area(self) -> float:
        return (self.x_max - self.x_min) * (self.y_max - self.y_min)


class StartPose(_Model):
    """A named start position (the lab's A-E); heading None means drawn at random each episode."""

    label: str = Field(min_length=1, max_length=16)
    x: Metres
    y: Metres
    heading_deg: float | None = Field(None, ge=-360, le=360)


class Starts(_Model):
    """Where episodes start: a draw over regions, or a fixed list of poses (exactly one of them).

    With regions, `count` limits the possible start positions to that many, drawn once over the regions from
    `layout_seed` (the paper lists "the number of possible initial conditions" under each arena); None draws
    a new position every episode. The heading is random every episode either way.
    """

    regions: list[Rect] = Field(default_factory=list, max_length=16)
    poses: list[StartPose] = Field(default_factory=list, max_length=64)
    count: int | None = Field(None, ge=1, le=10_000, description="number of possible start positions")
    layout_seed: int = Field(0, ge=0, lt=2**32, description="seeds the draw of the `count` positions")

    @model_validator(mode="after")
    def _one_kind(self) -> Starts:
        if bool(self.regions) == bool(self.poses):
            raise ValueError("give either start regions or start poses (exactly one of them)")
        if self.count is not None and self.poses:
            raise ValueError("count: only start regions take a count; start poses are a fixed list already")
        return self


class Episode(_Model):
    control_hz: float = Field(10.0, ge=1, le=100, description="control steps per second")
    duration_s: float = Field(60.0, gt=0, le=600, description="t_epi: the episode's time limit")


class Scenario(_Model):
    name: str = Field("custom", min_length=1, max_length=64)
    description: str = Field("", max_length=500)
    arena: Arena = Field(default_factory=Arena)
    obstacles: list[Obstacle] = Field(default_factory=list, max_length=200)
    destination: Point
    goal_radius_m: float = Field(0.25, gt=0, le=5)
    starts: Starts
    platform: str = "compact"
    sonar_cone_deg: float | None = Field(
        None,
        gt=0,
        le=180,
        description="each sonar's cone, full opening in degrees; left out, the platform's (45 on compact, 30 on "
        "pioneer-3dx). The paper gives no cone width: a setting, so a finding that may rest on it can be tested",
    )
    episode: Episode = Field(default_factory=Episode)
    objective: ObjectiveWeights = Field(default_factory=ObjectiveWeights)
    speed_map: SpeedMap | None = Field(
        None, description="F: path quality to speed; left out, the platform's (a tuned Pioneer has its own)"
    )
    noise: NoiseSchedule = Field(default_factory=NoiseSchedule)

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        if self.platform not in PLATFORMS:
            raise ValueError(f"platform: unknown platform {self.platform!r}; allowed: {', '.join(sorted(PLATFORMS))}")
        if self.speed_map is None:  # written out, so a stored scenario says which map it drove with
            self.speed_map = get_platform(self.platform).speed_map
        w, h = self.arena.width_m, self.arena.height_m
        for i, ob in enumerate(self.obstacles):
            if not (0 <= ob.x <= w and 0 <= ob.y <= h):
                raise ValueError(f"obstacles.{i}: centre ({ob.x}, {ob.y}) is outside the arena")
        d = self.destination
        if not (0 < d.x < w and 0 < d.y < h):
            raise ValueError(
                f"destination: ({d.x}, {d.y}) is outside the {w} x {h} m arena; allowed: 0 < x < {w}, 0 < y < {h}"
            )
        for i, ob in enumerate(self.obstacles):
            if ob.clearance(d.x, d.y) < 0:
                raise ValueError(f"destination: ({d.x}, {d.y}) is inside obstacles.{i}")
        body = get_platform(self.platform).radius_m
        for i, r in enumerate(self.starts.regions):
            if r.x_max > w or r.y_max > h:
                raise ValueError(f"starts.regions.{i}: reaches outside the {w} x {h} m arena")
            if not self._has_room(r, body + START_MARGIN_M):
                raise ValueError(
                    f"starts.regions.{i}: no room for the {self.platform} robot (it needs "
                    f"{body + START_MARGIN_M:.2f} m of clearance from obstacles and walls)"
                )
        for i, p in enumerate(self.starts.poses):
            room = body + START_MARGIN_M
            if not (room <= p.x <= w - room and room <= p.y <= h - room):
                raise ValueError(
                    f"starts.poses.{i}: ({p.x}, {p.y}) leaves no room for the {self.platform} "
                    f"robot (radius {body:.2f} m) inside the arena"
                )
            for j, ob in enumerate(self.obstacles):
                if ob.clearance(p.x, p.y) < room:
                    raise ValueError(f"starts.poses.{i}: ({p.x}, {p.y}) puts the robot inside obstacles.{j}")
        return self

    def clearance(self, x: float, y: float) -> float:
        """Distance from (x, y) to the nearest obstacle surface or wall (negative inside an obstacle)."""
        walls = min(x, y, self.arena.width_m - x, self.arena.height_m - y)
        return min([walls] + [ob.clearance(x, y) for ob in self.obstacles])

    def _has_room(self, r: Rect, needed: float) -> bool:
        # A 21 x 21 grid over the region: coarse, but start positions need room, not a proof of it.
        xs = [r.x_min + (r.x_max - r.x_min) * k / 20 for k in range(21)]
        ys = [r.y_min + (r.y_max - r.y_min) * k / 20 for k in range(21)]
        return any(self.clearance(x, y) >= needed for x in xs for y in ys)

    def robot(self) -> Platform:
        """The platform that drives: the named one, with this scenario's sonar cone when it sets one."""
        platform = get_platform(self.platform)
        if self.sonar_cone_deg is None:
            return platform
        ring = platform.sonar.model_copy(update={"cone_deg": self.sonar_cone_deg})
        return platform.model_copy(update={"sonar": ring})

    @property
    def steps(self) -> int:
        return int(round(self.episode.duration_s * self.episode.control_hz))

    @property
    def dt(self) -> float:
        return 1.0 / self.episode.control_hz
