"""The sonar ring: what each transducer reads in a world of circles, axis-aligned squares and walls.

A sonar's reading is the distance from its mount point to the nearest obstacle point inside its
cone (a wedge of full opening `cone_deg` around its axis), capped at the ring's range. The paper's
robot sees the world only through these numbers (section 3.1), so they are computed exactly rather
than by sampling rays.

Why exact is cheap: every obstacle here is convex (a disc, a box, and each wall taken as the
half-plane beyond it), and so is the wedge, since `SonarRing` caps the opening at 180 degrees. The
nearest point of a convex set C inside the wedge W is either C's nearest point to the apex (when its
bearing lies inside W), or else it lies on W's boundary, i.e. on one of the two edge rays; otherwise
it would be a local, hence global, minimum of the distance over C other than C's nearest point. So
per obstacle: one nearest-point test and at most two ray casts.

Two implementations share one `read(x, y, heading, out)` signature:
- `FastSonar`: the rule above in one numba kernel per ring reading; the simulator's hot loop.
- `PymunkSonar`: the slow reference built on pymunk's own queries, used by the tests and as the
  "naive" variant of the benchmarks.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import pymunk
from numba import njit

from sim.geometry import ObstacleArrays, sonar_frame
from sim.platform import SonarRing

# --------------------------------------------------------------------------------------------------
# Exact cone sonar (numba)
#
# A wedge is given by its unit edge rays e1 (clockwise edge) and e2 (counter-clockwise edge). For an
# opening of at most 180 degrees a direction v is inside it exactly when cross(e1, v) >= 0 and
# cross(v, e2) >= 0.
#
# Each helper returns one obstacle's reading for one sonar (inf: not seen). They compute every case
# and then select, with no early exits, and the kernel runs each obstacle against the whole ring in
# its inner loop: LLVM vectorises that loop across sonars, which measured about twice as fast as
# per-sonar loops that skip obstacles early. error_model="numpy" lets a division by zero give inf
# (discarded by the select) instead of a Python exception check that would stop the vectorisation.

_kernel = njit(cache=True, error_model="numpy")


@_kernel
def _in_wedge(vx, vy, e1x, e1y, e2x, e2y):
    return (e1x * vy - e1y * vx >= 0.0) & (vx * e2y - vy * e2x >= 0.0)


@_kernel
def _wall(gap, ux, uy, e1x, e1y, e2x, e2y):
    """The half-plane beyond a wall: `gap` is the origin's distance to the wall line (<= 0: the
    origin is in or beyond the wall), (ux, uy) the unit normal pointing out of the arena."""
    seen = gap if _in_wedge(ux, uy, e1x, e1y, e2x, e2y) else np.inf
    # An edge ray heading towards the wall meets it at gap / cos(angle to the normal).
    k1 = ux * e1x + uy * e1y
    k2 = ux * e2x + uy * e2y
    seen = min(seen, gap / k1 if k1 > 0.0 else np.inf)
    seen = min(seen, gap / k2 if k2 > 0.0 else np.inf)
    return 0.0 if gap <= 0.0 else seen


@_kernel
def _ray_disc(along, across, r):
    """First hit of a ray with a disc (origin outside it), from the centre's coordinates along and
    across the ray."""
    h2 = r * r - across * across
    t = along - math.sqrt(max(h2, 0.0))
    return t if (along > 0.0) & (h2 >= 0.0) else np.inf


@_kernel
def _disc(dx, dy, r, e1x, e1y, e2x, e2y):
    """A circle obstacle whose centre is at (dx, dy) from the sonar's origin."""
    near = math.sqrt(dx * dx + dy * dy) - r
    # The centre's signed distances from the two edge lines, positive on the wedge's side; the
    # disc's nearest point has the centre's bearing.
    s1 = e1x * dy - e1y * dx
    s2 = dx * e2y - dy * e2x
    seen = near if (s1 >= 0.0) & (s2 >= 0.0) else np.inf
    seen = min(seen, _ray_disc(dx * e1x + dy * e1y, s1, r))
    seen = min(seen, _ray_disc(dx * e2x + dy * e2y, s2, r))
    return 0.0 if near <= 0.0 else seen


@_kernel
def _ray_box(ox, oy, ex, ey, x0, y0, x1, y1):
    """First hit of the ray from o along e with the box (slab method; o outside the box)."""
    # A ray parallel to a slab is inside it for all t or for none; a tiny nonzero slope gives the
    # same answer without a branch, and a branch here stops the vectorisation.
    ex = ex if ex != 0.0 else 1e-300
    ey = ey if ey != 0.0 else 1e-300
    ax = (x0 - ox) / ex
    bx = (x1 - ox) / ex
    ay = (y0 - oy) / ey
    by = (y1 - oy) / ey
    t_in = max(max(min(ax, bx), min(ay, by)), 0.0)
    t_out = min(max(ax, bx), max(ay, by))
    return t_in if t_in <= t_out else np.inf


@_kernel
def _box(ox, oy, x0, y0, x1, y1, e1x, e1y, e2x, e2y):
    """An axis-aligned box obstacle seen from (ox, oy)."""
    vx = min(max(ox, x0), x1) - ox
    vy = min(max(oy, y0), y1) - oy
    dist = math.sqrt(vx * vx + vy * vy)
    seen = dist if _in_wedge(vx, vy, e1x, e1y, e2x, e2y) else np.inf
    seen = min(seen, _ray_box(ox, oy, e1x, e1y, x0, y0, x1, y1))
    seen = min(seen, _ray_box(ox, oy, e2x, e2y, x0, y0, x1, y1))
    return 0.0 if dist == 0.0 else seen


@_kernel
def _world(ring, i):
    """Sonar i's origin and edge rays in the world frame, from the ring's scratch rows."""
    return ring[6, i], ring[7, i], ring[8, i], ring[9, i], ring[10, i], ring[11, i]


@_kernel
def _read_ring(x, y, heading, ring, range_m, circles, squares, width, height, out):
    """Fill out[i] with sonar i's reading.

    ring: (12, n); rows 0-5 are each sonar's mount x, mount y, e1x, e1y, e2x, e2y in the robot
    frame, rows 6-11 scratch for the same in the world frame at this pose. circles (3, Nc) and
    squares (4, Ns) are column-per-obstacle, so the inner loops read contiguous rows.
    """
    n = out.shape[0]
    if ring.shape[1] != n:
        raise ValueError("out must have one entry per sonar")
    c = math.cos(heading)
    s = math.sin(heading)
    for i in range(n):
        for k in range(3):  # mount point, then the two edge rays
            ring[6 + 2 * k, i] = c * ring[2 * k, i] - s * ring[2 * k + 1, i]
            ring[7 + 2 * k, i] = s * ring[2 * k, i] + c * ring[2 * k + 1, i]
        ring[6, i] += x
        ring[7, i] += y
    for i in range(n):
        ox, oy, e1x, e1y, e2x, e2y = _world(ring, i)
        best = min(range_m, _wall(ox, -1.0, 0.0, e1x, e1y, e2x, e2y))
        best = min(best, _wall(width - ox, 1.0, 0.0, e1x, e1y, e2x, e2y))
        best = min(best, _wall(oy, 0.0, -1.0, e1x, e1y, e2x, e2y))
        out[i] = min(best, _wall(height - oy, 0.0, 1.0, e1x, e1y, e2x, e2y))
    for j in range(circles.shape[1]):
        cx, cy, r = circles[0, j], circles[1, j], circles[2, j]
        for i in range(n):
            ox, oy, e1x, e1y, e2x, e2y = _world(ring, i)
            out[i] = min(out[i], _disc(cx - ox, cy - oy, r, e1x, e1y, e2x, e2y))
    for j in range(squares.shape[1]):
        x0, y0, x1, y1 = squares[0, j], squares[1, j], squares[2, j], squares[3, j]
        for i in range(n):
            ox, oy, e1x, e1y, e2x, e2y = _world(ring, i)
            out[i] = min(out[i], _box(ox, oy, x0, y0, x1, y1, e1x, e1y, e2x, e2y))


class FastSonar:
    """Exact cone sonar.

    `read` is one numba call with no allocation: everything that depends only on the ring (mount
    points, edge directions in the robot frame) is computed here, once. The kernel's per-pose
    scratch lives here too, so one instance serves one caller at a time (the kernel holds the GIL:
    threads are serialised, not corrupted).
    """

    def __init__(self, ring: SonarRing, obstacles: ObstacleArrays) -> None:
        self.ring = ring
        self.obstacles = obstacles
        self.n_sonars = len(ring.sonars)
        self.range_m = float(ring.range_m)
        self._ring = np.zeros((12, self.n_sonars))
        self._ring[:6] = sonar_frame(ring)
        # Private writable copies, one obstacle a column. Writable because numba's dispatcher checks
        # read-only arrays more slowly, which shows at a microsecond a call.
        self._circles = np.ascontiguousarray(obstacles.circles.T)
        self._squares = np.ascontiguousarray(obstacles.squares.T)

    def read(self, x: float, y: float, heading: float, out: np.ndarray) -> None:
        """Readings (metres) at pose (x, y, heading) into out, shape (n_sonars,) float64."""
        _read_ring(
            x,
            y,
            heading,
            self._ring,
            self.range_m,
            self._circles,
            self._squares,
            self.obstacles.width,
            self.obstacles.height,
            out,
        )


# --------------------------------------------------------------------------------------------------
# Clearance


@njit(cache=True)
def _clearance(circles, squares, width, height, x, y):
    best = min(min(x, width - x), min(y, height - y))
    for j in range(circles.shape[0]):
        best = min(best, math.hypot(x - circles[j, 0], y - circles[j, 1]) - circles[j, 2])
    for j in range(squares.shape[0]):
        # Signed distance to a box, the same formula as scenario.Square.clearance.
        dx = max(squares[j, 0] - x, x - squares[j, 2])
        dy = max(squares[j, 1] - y, y - squares[j, 3])
        outside = math.hypot(max(dx, 0.0), max(dy, 0.0))
        best = min(best, outside + min(max(dx, dy), 0.0))
    return best


def nearest_clearance(obstacles: ObstacleArrays, x: float, y: float) -> float:
    """Distance from (x, y) to the nearest obstacle surface or wall; negative inside an obstacle or
    beyond a wall (for walls, minus the depth past the nearest wall line)."""
    ob = obstacles
    return float(_clearance(ob.circles, ob.squares, ob.width, ob.height, float(x), float(y)))


# The parts of a world, in the order `ClearanceQuery.nearest` numbers them: the walls x = 0, x = width, y = 0
# and y = height (parts 0-3), then the circles, then the squares, each in the order of ObstacleArrays.
N_WALLS = 4


@njit(cache=True)
def _part_clearance(circles, squares, width, height, x, y, k):
    """The clearance from (x, y) of part k alone, by the formulas of _clearance."""
    if k < N_WALLS:
        return (x, width - x, y, height - y)[k]
    j = k - N_WALLS
    if j < circles.shape[0]:
        return math.hypot(x - circles[j, 0], y - circles[j, 1]) - circles[j, 2]
    j -= circles.shape[0]
    dx = max(squares[j, 0] - x, x - squares[j, 2])
    dy = max(squares[j, 1] - y, y - squares[j, 3])
    return math.hypot(max(dx, 0.0), max(dy, 0.0)) + min(max(dx, dy), 0.0)


@njit(cache=True)
def _nearest_parts(circles, squares, width, height, x, y):
    """(clearance, its part, the clearance of the second-nearest part); the first is _clearance's value, the
    minimum of the same numbers."""
    best = np.inf
    second = np.inf
    nearest = -1
    for k in range(N_WALLS + circles.shape[0] + squares.shape[0]):
        d = _part_clearance(circles, squares, width, height, x, y, k)
        if d < best:
            best, second, nearest = d, best, k
        elif d < second:
            second = d
    return best, nearest, second


class ClearanceQuery:
    """`nearest_clearance` bound to one world for the simulator's per-step query, which also wants to know
    whether more than one part of the world is near (see World.contact_bearing).

    It holds private writable copies of the arrays, which numba's dispatcher takes faster than the shared
    read-only ones (as in FastSonar). x and y must be Python floats.
    """

    def __init__(self, obstacles: ObstacleArrays) -> None:
        self._args = (obstacles.circles.copy(), obstacles.squares.copy(), obstacles.width, obstacles.height)

    def nearest(self, x: float, y: float) -> tuple[float, int, float]:
        """(clearance at (x, y), the nearest part's number, the second-nearest part's clearance)."""
        return _nearest_parts(*self._args, x, y)


# --------------------------------------------------------------------------------------------------
# Reference sonar (pymunk)


class PymunkSonar:
    """Slow reference: the same sensor from pymunk's own queries, independent of the kernel above.

    A fan of `segment_query_first` rays across each cone (edges included) gives points of the cone
    that are surely on obstacles, so its minimum never undershoots. It can overshoot when a shape's
    nearest point falls between two rays (to first order at a box corner pointing at the sonar), so
    each shape's nearest point from `point_query` is added when its bearing is inside the cone. With
    both edges in the fan this is exact up to pymunk's arithmetic, by the convexity argument in the
    module docstring.
    """

    def __init__(self, ring: SonarRing, obstacles: ObstacleArrays, fan_step_deg: float = 0.25) -> None:
        self.ring = ring
        self.obstacles = obstacles
        self.n_sonars = len(ring.sonars)
        self.range_m = float(ring.range_m)
        self.space = pymunk.Space()
        body = self.space.static_body
        shapes: list[pymunk.Shape] = [pymunk.Circle(body, r, (cx, cy)) for cx, cy, r in obstacles.circles.tolist()]
        shapes += [
            pymunk.Poly(body, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]) for x0, y0, x1, y1 in obstacles.squares.tolist()
        ]
        w, h = obstacles.width, obstacles.height
        corners = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
        shapes += [pymunk.Segment(body, corners[k - 1], corners[k], 0.0) for k in range(4)]
        self.space.add(*shapes)
        self._shapes = shapes
        n_rays = math.ceil(ring.cone_deg / fan_step_deg) + 1
        self._fan = np.radians(np.linspace(-ring.cone_deg / 2, ring.cone_deg / 2, n_rays)).tolist()
        self._cos_half = math.cos(math.radians(ring.cone_deg) / 2)
        self._filter = pymunk.ShapeFilter()

    def read(self, x: float, y: float, heading: float, out: np.ndarray) -> None:
        c, s = math.cos(heading), math.sin(heading)
        for i, sonar in enumerate(self.ring.sonars):
            ox = x + c * sonar.x - s * sonar.y
            oy = y + s * sonar.x + c * sonar.y
            out[i] = self._read_one(ox, oy, heading + math.radians(sonar.angle_deg))

    def _read_one(self, ox: float, oy: float, axis: float) -> float:
        ob = self.obstacles
        # Segment walls have no inside: an origin on or past one is in the solid around the arena.
        if not (0.0 < ox < ob.width and 0.0 < oy < ob.height):
            return 0.0
        origin = (ox, oy)
        best = self.range_m
        for shape in self._shapes:
            q = shape.point_query(origin)
            if q.distance <= 0.0:
                return 0.0
            vx, vy = q.point.x - ox, q.point.y - oy
            if vx * math.cos(axis) + vy * math.sin(axis) >= q.distance * self._cos_half:
                best = min(best, q.distance)
        r = self.range_m
        for a in self._fan:
            end = (ox + r * math.cos(axis + a), oy + r * math.sin(axis + a))
            hit = self.space.segment_query_first(origin, end, 0.0, self._filter)
            if hit is not None:
                best = min(best, hit.alpha * r)
        return best


def make_sonar(
    kind: Literal["fast", "reference"], ring: SonarRing, obstacles: ObstacleArrays
) -> FastSonar | PymunkSonar:
    """The exact numba sonar ("fast") or the pymunk reference ("reference")."""
    if kind == "fast":
        return FastSonar(ring, obstacles)
    if kind == "reference":
        return PymunkSonar(ring, obstacles)
    raise ValueError(f"unknown sonar kind {kind!r}; allowed: fast, reference")
