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

# pymunk routes every attribute assignment on a Body through a Python-level __setattr__ (a typing aid) before
# the property's setter. Calling the public setters directly makes the same Chipmunk call at half the cost,
# which counts when the velocity is set a few times every control step.
_set_velocity = pymunk.Body.velocity.fset
_set_angular_velocity = pymunk.Body.angular_velocity.fset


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

        self.platform = platform
        self.body, self.shape = self._robot()
        self.space.add(self.body, self.shape)
        # How far the body reaches from its rotation centre, and how far a turn sweeps a point of its
        # outline per radian (a circle turning about its centre sweeps nothing new).
        if platform.footprint == "circle":
            self.reach, self.turn_sweep = platform.radius_m, 0.0
        else:
            self.reach = max(math.hypot(x, y) for x, y in platform.box_corners())
            self.turn_sweep = self.reach

    def _robot(self) -> tuple[pymunk.Body, pymunk.Shape]:
        p = self.platform
        if p.footprint == "circle":
            body = pymunk.Body(p.mass_kg, pymunk.moment_for_circle(p.mass_kg, 0, p.radius_m))
            shape: pymunk.Shape = pymunk.Circle(body, p.radius_m)
        else:
            corners = p.box_corners()
            body = pymunk.Body(p.mass_kg, pymunk.moment_for_poly(p.mass_kg, corners))
            shape = pymunk.Poly(body, corners)
        shape.collision_type = ROBOT
        shape.friction = 0.0
        shape.elasticity = 0.0
        return body, shape

    def _add_walls(self, w: float, h: float) -> None:
        corners = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
        for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
            wall = pymunk.Segment(self.space.static_body, a, b, 0.0)
            wall.collision_type = OBSTACLE
            wall.friction = 0.0
            self.space.add(wall)

    def place(self, x: float, y: float, heading: float) -> None:
        # A new body for every episode: pymunk keeps solver state on the old one (the bias velocity of its
        # last penetration correction, cached contacts) that would steer the first step of the next
        # episode, making an episode depend on the one before it (and a resumed run differ from an
        # uninterrupted one).
        self.space.remove(self.body, self.shape)
        self.body, self.shape = self._robot()
        self.body.position = (x, y)
        self.body.angle = heading
        self.space.add(self.body, self.shape)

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
        step = self.space.step
        for _ in range(substeps):
            a = body.angle
            _set_velocity(body, (v * math.cos(a), v * math.sin(a)))
            _set_angular_velocity(body, omega)
            step(h)
        _set_velocity(body, (0.0, 0.0))
        _set_angular_velocity(body, 0.0)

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
