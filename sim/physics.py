"""The physical world in pymunk: static obstacles and walls, and the robot's rigid body.

The robot is a dynamic body whose velocity the drive sets every step; pymunk's contact solver then keeps it
out of obstacles, so an obstacle is never passed through however the robot is driven. pymunk steps are
discrete, so near obstacles one control step is split into substeps small enough that the body cannot sink
into an obstacle by more than a few millimetres before the solver pushes it out; in open space one step does.
"""

from __future__ import annotations

import math

import pymunk

from sim.platform import Platform
from sim.scenario import Circle, Scenario

ROBOT = 1
OBSTACLE = 2
# pymunk's default slop (0.1) assumes pixels; our unit is the metre.
COLLISION_SLOP_M = 0.001
SUBSTEP_TRAVEL_M = 0.01
MAX_SUBSTEPS = 20


class World:
    """One pymunk space with the scenario's walls and obstacles and one robot body."""

    def __init__(self, scenario: Scenario, platform: Platform) -> None:
        self.space = pymunk.Space()
        self.space.gravity = (0.0, 0.0)
        self.space.collision_slop = COLLISION_SLOP_M
        self.space.iterations = 20
        self._add_walls(scenario.arena.width_m, scenario.arena.height_m)
        for ob in scenario.obstacles:
            if isinstance(ob, Circle):
                shape = pymunk.Circle(self.space.static_body, ob.radius_m, (ob.x, ob.y))
            else:
                shape = pymunk.Poly(self.space.static_body, ob.corners())
            shape.collision_type = OBSTACLE
            shape.friction = 0.0
            self.space.add(shape)

        if platform.footprint == "circle":
            moment = pymunk.moment_for_circle(platform.mass_kg, 0, platform.radius_m)
            self.body = pymunk.Body(platform.mass_kg, moment)
            self.shape = pymunk.Circle(self.body, platform.radius_m)
        else:
            corners = platform.box_corners()
            moment = pymunk.moment_for_poly(platform.mass_kg, corners)
            self.body = pymunk.Body(platform.mass_kg, moment)
            self.shape = pymunk.Poly(self.body, corners)
        self.shape.collision_type = ROBOT
        self.shape.friction = 0.0
        self.shape.elasticity = 0.0
        self.space.add(self.body, self.shape)
        # How far the body reaches from its rotation centre, and how far a turn sweeps a point of its
        # outline per radian (a circle turning about its centre sweeps nothing new).
        if platform.footprint == "circle":
            self.reach, self.turn_sweep = platform.radius_m, 0.0
        else:
            self.reach = max(math.hypot(x, y) for x, y in platform.box_corners())
            self.turn_sweep = self.reach

    def _add_walls(self, w: float, h: float) -> None:
        corners = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
        for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
            wall = pymunk.Segment(self.space.static_body, a, b, 0.0)
            wall.collision_type = OBSTACLE
            wall.friction = 0.0
            self.space.add(wall)

    def place(self, x: float, y: float, heading: float) -> None:
        self.body.position = (x, y)
        self.body.angle = heading
        self.body.velocity = (0.0, 0.0)
        self.body.angular_velocity = 0.0
        self.space.reindex_shapes_for_body(self.body)

    def advance(self, v: float, omega: float, dt: float, clearance: float) -> None:
        """Drive at forward speed v (m/s) and turn rate omega (rad/s) for dt seconds.

        `clearance` is a lower bound on the free space around the body; it decides how finely to step.
        """
        travel = abs(v) * dt + abs(omega) * dt * self.turn_sweep
        substeps = 1
        if travel > 0 and clearance < travel + SUBSTEP_TRAVEL_M:
            substeps = min(MAX_SUBSTEPS, math.ceil(travel / SUBSTEP_TRAVEL_M))
        h = dt / substeps
        body = self.body
        for _ in range(substeps):
            a = body.angle
            body.velocity = (v * math.cos(a), v * math.sin(a))
            body.angular_velocity = omega
            self.space.step(h)
        body.velocity = (0.0, 0.0)
        body.angular_velocity = 0.0

    def contact_bearing(self) -> float | None:
        """Where the body touches an obstacle or a wall: the contact's bearing from the nose in radians,
        in [-pi, pi); None when it touches nothing."""
        for hit in self.space.shape_query(self.shape):
            if hit.shape is None or hit.shape.collision_type != OBSTACLE:
                continue
            points = hit.contact_point_set.points
            if not points:
                continue
            p = points[0].point_a
            x, y, h = self.pose()
            return (math.atan2(p.y - y, p.x - x) - h + math.pi) % (2 * math.pi) - math.pi
        return None

    def pose(self) -> tuple[float, float, float]:
        p = self.body.position
        return p.x, p.y, self.body.angle
