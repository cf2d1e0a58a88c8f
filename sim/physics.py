"""The physical world in pymunk: static obstacles and walls, and the robot's rigid body.

The robot is a dynamic body whose velocity the drive sets every step; pymunk's contact solver then keeps it
out of obstacles, so an obstacle is never passed through however the robot is driven. pymunk steps are
discrete, so near obstacles one control step is split into substeps small enough that the body cannot sink
into an obstacle by more than a few millimetres before the solver pushes it out; in open space one step does.
"""

from __future__ import annotations

import math

import pymunk

from sim import chipmunk
from sim.engine_contract import MAX_SUBSTEPS, SUBSTEP_TRAVEL_M, body_reach
from sim.platform import Platform
from sim.scenario import Circle, Scenario

ROBOT = 1
OBSTACLE = 2
# pymunk's default slop (0.1) assumes pixels; our unit is the metre.
COLLISION_SLOP_M = 0.001

# The per-step reads and writes of the body go straight to Chipmunk through pymunk's own binding (sim/chipmunk.py,
# on the body's Chipmunk handle): the same C functions that pymunk's Body properties call, minus their Python
# layers (a __setattr__ hook, an assert, a Vec2d per read), which here cost more than the C physics step itself.
# Everything else (building the world, stepping the space, queries) uses pymunk's API.
_cp = chipmunk.lib


class World:
    """One pymunk space with the scenario's walls and obstacles and one robot body."""

    def __init__(self, scenario: Scenario, platform: Platform) -> None:
        self.space = pymunk.Space()
        self.space.gravity = (0.0, 0.0)
        self.space.collision_slop = COLLISION_SLOP_M
        self.space.iterations = 20
        walls = self._add_walls(scenario.arena.width_m, scenario.arena.height_m)
        circles: list[pymunk.Shape] = []
        squares: list[pymunk.Shape] = []
        for ob in scenario.obstacles:
            if isinstance(ob, Circle):
                shape = pymunk.Circle(self.space.static_body, ob.radius_m, (ob.x, ob.y))
                circles.append(shape)
            else:
                shape = pymunk.Poly(self.space.static_body, ob.corners())
                squares.append(shape)
            shape.collision_type = OBSTACLE
            shape.friction = 0.0
            self.space.add(shape)
        # The static shapes numbered as sim.sonar numbers the parts of the world (ClearanceQuery.nearest):
        # the walls x = 0, x = w, y = 0, y = h, then the circles, then the squares.
        self.parts = [walls[3], walls[1], walls[0], walls[2]] + circles + squares

        self.platform = platform
        self._place_body(*self._robot())
        # How far the body reaches from its rotation centre, and how far a turn sweeps a point of its
        # outline per radian.
        self.reach, self.turn_sweep = body_reach(platform)
        # The Chipmunk handles of the static parts, for the pairwise contact test.
        self._part_handles = [chipmunk.handle(part) for part in self.parts]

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

    def _add_walls(self, w: float, h: float) -> list[pymunk.Segment]:
        """The walls along y = 0, x = w, y = h and x = 0, in that order."""
        corners = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
        walls = []
        for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
            wall = pymunk.Segment(self.space.static_body, a, b, 0.0)
            wall.collision_type = OBSTACLE
            wall.friction = 0.0
            self.space.add(wall)
            walls.append(wall)
        return walls

    def place(self, x: float, y: float, heading: float) -> None:
        # A new body for every episode: pymunk keeps solver state on the old one (the bias velocity of its
        # last penetration correction, cached contacts) that would steer the first step of the next
        # episode, making an episode depend on the one before it (and a resumed run differ from an
        # uninterrupted one).
        self.space.remove(self.body, self.shape)
        body, shape = self._robot()
        body.position = (x, y)
        body.angle = heading
        self._place_body(body, shape)

    def _place_body(self, body: pymunk.Body, shape: pymunk.Shape) -> None:
        self.body, self.shape = body, shape
        self._body_handle, self._shape_handle = chipmunk.handle(body), chipmunk.handle(shape)
        self.space.add(body, shape)

    def advance(self, v: float, omega: float, dt: float, clearance: float) -> tuple[float, float, float]:
        """Drive at forward speed v (m/s) and turn rate omega (rad/s) for dt seconds; returns the new pose.

        `clearance` is a lower bound on the free space around the body; it decides how finely to step.
        """
        travel = abs(v) * dt + abs(omega) * dt * self.turn_sweep
        substeps = 1
        if travel > 0 and clearance < travel + SUBSTEP_TRAVEL_M:
            substeps = min(MAX_SUBSTEPS, math.ceil(travel / SUBSTEP_TRAVEL_M))
        h = dt / substeps
        body = self._body_handle
        step = self.space.step
        # The drive's velocity is set once per control step, not before every substep: chipmunk moves the
        # body with its velocity before it solves contacts, so setting it again each substep would undo the
        # solver's answer and let the robot push on into what it touches. Set once, the body sinks in by at
        # most one substep's travel (5 mm) before the solver stops it.
        a = _cp.cpBodyGetAngle(body)
        _cp.cpBodySetVelocity(body, (v * math.cos(a), v * math.sin(a)))
        _cp.cpBodySetAngularVelocity(body, omega)
        for _ in range(substeps):
            step(h)
        # The body keeps the solver's last velocity until the next call sets its own before stepping: nothing
        # reads it in between, so zeroing it here would be two wasted pymunk calls per control step.
        return self.pose()

    def contact_bearing(self, pose: tuple[float, float, float] | None = None, only: int | None = None) -> float | None:
        """Where the body touches an obstacle or a wall: the contact's bearing from the nose in radians,
        in [-pi, pi); None when it touches nothing. `pose`: the body's pose, when the caller has it.

        `only`: the index in `parts` of the one wall or obstacle that can be touching, when the caller knows
        that nothing else is near. The space query runs Chipmunk's pairwise test (cpShapesCollide) on every
        shape near the body and reports those it finds touching, so with a single candidate that test alone
        gives the same answer, without the Python objects pymunk builds for each hit (some 4 us a query).
        """
        if only is not None:
            contact = _cp.cpShapesCollide(self._shape_handle, self._part_handles[only])
            if not contact.count:
                return None
            p = contact.points[0].pointA
            return self._bearing(p.x, p.y, pose)
        for hit in self.space.shape_query(self.shape):
            if hit.shape is None or hit.shape.collision_type != OBSTACLE:
                continue
            points = hit.contact_point_set.points
            if not points:
                continue
            p = points[0].point_a
            return self._bearing(p.x, p.y, pose)
        return None

    def _bearing(self, px: float, py: float, pose: tuple[float, float, float] | None) -> float:
        """The bearing of the point (px, py) from the nose, in [-pi, pi)."""
        x, y, h = pose if pose is not None else self.pose()
        return (math.atan2(py - y, px - x) - h + math.pi) % (2 * math.pi) - math.pi

    def pose(self) -> tuple[float, float, float]:
        body = self._body_handle
        p = _cp.cpBodyGetPosition(body)
        return p.x, p.y, _cp.cpBodyGetAngle(body)
