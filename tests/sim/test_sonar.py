"""The sonar ring: the exact kernel against brute-force geometry, pymunk and hand cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim.geometry import ObstacleArrays, obstacle_arrays
from sim.platform import COMPACT, PIONEER_3DX, Sonar, SonarRing
from sim.scenario import Circle, Point, Rect, Scenario, Square, Starts
from sim.sonar import FastSonar, PymunkSonar, make_sonar, nearest_clearance

# --------------------------------------------------------------------------------------------------
# Brute force, plain numpy and independent of the kernel: sample every obstacle boundary and wall
# densely, keep the samples inside the cone, take the nearest.

SPACING = 2e-3  # metres between boundary samples


def _segment(a: tuple[float, float], b: tuple[float, float]) -> np.ndarray:
    n = math.ceil(math.dist(a, b) / SPACING) + 1
    t = np.linspace(0.0, 1.0, n)[:, None]
    return (1 - t) * np.asarray(a) + t * np.asarray(b)


def boundary_samples(world: ObstacleArrays) -> np.ndarray:
    parts = [np.zeros((0, 2))]
    for cx, cy, r in world.circles:
        t = np.linspace(0.0, 2 * np.pi, math.ceil(2 * np.pi * r / SPACING), endpoint=False)
        parts.append(np.column_stack([cx + r * np.cos(t), cy + r * np.sin(t)]))
    boxes = [tuple(q) for q in world.squares] + [(0.0, 0.0, world.width, world.height)]
    for x0, y0, x1, y1 in boxes:
        corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        parts += [_segment(corners[k - 1], corners[k]) for k in range(4)]
    return np.vstack(parts)


def origin_is_solid(world: ObstacleArrays, x: float, y: float) -> bool:
    """Inside a circle or square, or on/beyond a wall."""
    if not (0 < x < world.width and 0 < y < world.height):
        return True
    c, q = world.circles, world.squares
    in_circle = np.hypot(c[:, 0] - x, c[:, 1] - y) < c[:, 2]
    in_square = (q[:, 0] < x) & (x < q[:, 2]) & (q[:, 1] < y) & (y < q[:, 3])
    return bool(in_circle.any() or in_square.any())


def sonar_frame(sonar: Sonar, x: float, y: float, heading: float) -> tuple[np.ndarray, float]:
    c, s = math.cos(heading), math.sin(heading)
    origin = np.array([x + c * sonar.x - s * sonar.y, y + s * sonar.x + c * sonar.y])
    return origin, heading + math.radians(sonar.angle_deg)


def brute_reading(world, samples, ring: SonarRing, sonar: Sonar, pose) -> tuple[float, float]:
    """(strict, loose): the nearest sample inside the cone, and the nearest within SPACING of it.

    The exact reading can be no larger than `strict` (every sample in the cone is a real obstacle
    point), and no smaller than `loose` - SPACING: the true nearest point lies on some boundary, and
    a sample lies within SPACING of it (so within SPACING of the cone) even where only a sliver of
    the obstacle pokes into the cone.
    """
    origin, axis = sonar_frame(sonar, *pose)
    if origin_is_solid(world, *origin):
        return 0.0, 0.0
    v = samples - origin
    dist = np.hypot(v[:, 0], v[:, 1])
    half = math.radians(ring.cone_deg) / 2
    off_axis = (np.arctan2(v[:, 1], v[:, 0]) - axis + np.pi) % (2 * np.pi) - np.pi
    in_cone = np.abs(off_axis) <= half
    to_edge = []
    for edge in (axis - half, axis + half):
        e = np.array([math.cos(edge), math.sin(edge)])
        t = np.maximum(v @ e, 0.0)[:, None]
        to_edge.append(np.hypot(*(v - t * e).T))
    to_cone = np.where(in_cone, 0.0, np.minimum(*to_edge))
    strict = min(ring.range_m, dist[in_cone].min(initial=np.inf))
    loose = min(ring.range_m, dist[to_cone <= SPACING].min(initial=np.inf))
    return strict, loose


# --------------------------------------------------------------------------------------------------
# Random worlds: circles and squares in a 5 x 5 arena, a pose outside them, a random ring.

coord = st.floats(0.0, 5.0)
sonars = st.builds(Sonar, x=st.floats(-0.3, 0.3), y=st.floats(-0.3, 0.3), angle_deg=st.floats(-180, 360))
rings = st.builds(
    SonarRing,
    sonars=st.lists(sonars, min_size=1, max_size=16),
    range_m=st.floats(1.0, 6.0),
    cone_deg=st.floats(5.0, 90.0),
)


@st.composite
def worlds(draw) -> tuple[ObstacleArrays, tuple[float, float, float]]:
    pose = (draw(st.floats(0.05, 4.95)), draw(st.floats(0.05, 4.95)), draw(st.floats(-4.0, 4.0)))
    circles = draw(st.lists(st.tuples(coord, coord, st.floats(0.05, 0.6)), max_size=8))
    squares = []
    for cx, cy, side in draw(st.lists(st.tuples(coord, coord, st.floats(0.1, 1.0)), max_size=5)):
        squares.append((cx - side / 2, cy - side / 2, cx + side / 2, cy + side / 2))
    # Drop whatever the robot's centre is in (the sonar origins may still be inside something).
    x, y = pose[0], pose[1]
    circles = [c for c in circles if math.hypot(c[0] - x, c[1] - y) > c[2] + 0.01]
    squares = [q for q in squares if not (q[0] - 0.01 < x < q[2] + 0.01 and q[1] - 0.01 < y < q[3] + 0.01)]
    world = ObstacleArrays(np.array(circles).reshape(-1, 3), np.array(squares).reshape(-1, 4), 5, 5)
    return world, pose


def fast_reading(ring: SonarRing, world: ObstacleArrays, pose) -> np.ndarray:
    out = np.full(len(ring.sonars), np.nan)
    FastSonar(ring, world).read(*pose, out)
    return out


@settings(max_examples=150, deadline=None)
@given(worlds(), rings)
def test_fast_agrees_with_brute_force_geometry(world_pose, ring):
    world, pose = world_pose
    samples = boundary_samples(world)
    got = fast_reading(ring, world, pose)
    for sonar, reading in zip(ring.sonars, got, strict=True):
        strict, loose = brute_reading(world, samples, ring, sonar, pose)
        assert reading <= strict + 1e-9
        assert reading >= loose - SPACING - 1e-9


@settings(max_examples=40, deadline=None)
@given(worlds(), rings)
def test_fast_agrees_with_pymunk_reference(world_pose, ring):
    world, pose = world_pose
    reference = np.full(len(ring.sonars), np.nan)
    PymunkSonar(ring, world).read(*pose, reference)
    np.testing.assert_allclose(fast_reading(ring, world, pose), reference, rtol=0, atol=1e-6)


# --------------------------------------------------------------------------------------------------
# Hand-computed cases. One sonar, cone 30 degrees (15 each side), unless said otherwise.


def one_sonar(x=0.0, y=0.0, angle_deg=0.0, range_m=4.0, cone_deg=30.0) -> SonarRing:
    return SonarRing(sonars=[Sonar(x=x, y=y, angle_deg=angle_deg)], range_m=range_m, cone_deg=cone_deg)


def world(circles=(), squares=(), size=20.0) -> ObstacleArrays:
    return ObstacleArrays(
        np.array(circles, dtype=float).reshape(-1, 3),
        np.array(squares, dtype=float).reshape(-1, 4),
        size,
        size,
    )


def both(ring, obstacles, pose) -> tuple[float, ...]:
    """The fast reading, after checking that the pymunk reference gives the same."""
    fast = fast_reading(ring, obstacles, pose)
    reference = np.full(len(ring.sonars), np.nan)
    PymunkSonar(ring, obstacles).read(*pose, reference)
    np.testing.assert_allclose(fast, reference, atol=1e-9)
    return tuple(fast)


def test_circle_straight_ahead():
    # Mount 0.1 m ahead of the centre at (1, 10); circle centre 2 m ahead of the robot, radius 0.3.
    ring = one_sonar(x=0.1)
    assert both(ring, world([(3.0, 10.0, 0.3)]), (1.0, 10.0, 0.0)) == pytest.approx((1.6,))
    # The same, robot turned to face +y: the mount turns with it.
    assert both(ring, world([(10.0, 3.0, 0.3)]), (10.0, 1.0, math.pi / 2)) == pytest.approx((1.6,))


def test_circle_just_outside_the_cone_is_not_seen():
    # Centre at bearing 25 degrees, 2 m away, radius 0.3: it spans 25 +- asin(0.15) = 16.4..33.6
    # degrees.
    b = math.radians(25)
    circle = (10 + 2 * math.cos(b), 10 + 2 * math.sin(b), 0.3)
    assert both(one_sonar(), world([circle]), (10.0, 10.0, 0.0)) == (4.0,)


def test_circle_poking_into_the_cone_is_read_along_the_edge_ray():
    # Centre at bearing 20 degrees (outside the cone), 2 m away, radius 0.3: spans 11.4..28.6
    # degrees, so the 15-degree edge ray meets it, at d cos(5) - sqrt(r^2 - (d sin 5)^2) along the
    # ray.
    d, r, off = 2.0, 0.3, math.radians(5)
    b = math.radians(20)
    circle = (10 + d * math.cos(b), 10 + d * math.sin(b), r)
    expected = d * math.cos(off) - math.sqrt(r**2 - (d * math.sin(off)) ** 2)
    (got,) = both(one_sonar(), world([circle]), (10.0, 10.0, 0.0))
    assert got == pytest.approx(expected, abs=1e-12)
    assert got > d - r  # farther than the circle's nearest point, which is outside the cone


def test_wall_straight_ahead_and_at_an_angle():
    arena = world(size=5.0)
    assert both(one_sonar(x=0.1), arena, (1.0, 2.5, 0.0)) == pytest.approx((3.9,))
    # Axis at 30 degrees: the edges at 15 and 45 degrees meet the right wall (4 m away) at 4 / cos
    # 15 and the top wall (2.5 m away) at 2.5 / sin 45; neither wall's foot of perpendicular is in
    # the cone.
    expected = min(4 / math.cos(math.radians(15)), 2.5 / math.sin(math.radians(45)))
    got = both(one_sonar(range_m=5.0), arena, (1.0, 2.5, math.radians(30)))
    assert got == pytest.approx((expected,))


def test_square_face_and_corner():
    square = (2.0, 2.0, 3.0, 3.0)
    assert both(one_sonar(), world(squares=[square]), (1.0, 2.5, 0.0)) == pytest.approx((1.0,))
    # Approached along the diagonal, the nearest point is the corner (2, 2).
    got = both(one_sonar(), world(squares=[square]), (1.0, 1.0, math.pi / 4))
    assert got == pytest.approx((math.sqrt(2),))


def test_nothing_within_range_reads_the_range():
    ring = COMPACT.sonar
    assert both(ring, world(), (10.0, 10.0, 0.3)) == (ring.range_m,) * len(ring.sonars)


def test_origin_inside_an_obstacle_reads_zero():
    ring = one_sonar(x=0.2)  # mount at (2.2, 2) with the robot at (2, 2), heading 0
    assert both(ring, world([(2.3, 2.0, 0.15)]), (2.0, 2.0, 0.0)) == (0.0,)
    assert both(ring, world(squares=[(2.1, 1.9, 2.5, 2.1)]), (2.0, 2.0, 0.0)) == (0.0,)
    # A mount point pushed through a wall is inside the solid around the arena.
    assert both(ring, world(size=5.0), (4.9, 2.5, 0.0)) == (0.0,)


def test_pioneer_ring_in_an_empty_box():
    # Robot centred in the empty 5 x 5 arena facing +x; each sonar's origin is 2.5 m minus its mount
    # offset from a wall. Sonars at +-10, +-90 and +-170 degrees have a wall's perpendicular inside
    # their cone; the others read along an edge ray: +-30 and +-150 at 15 degrees off the wall's
    # normal, +-50 and +-130 at 25 degrees off the side wall's normal (cos 25 = sin 65).
    c15, s65 = math.cos(math.radians(15)), math.sin(math.radians(65))
    front_left = [
        2.5 - 0.136,  # 90: the side wall
        (2.5 - 0.119) / s65,  # 50
        (2.5 - 0.148) / c15,  # 30: the front wall
        2.5 - 0.166,  # 10: the front wall
    ]
    rear_left = [
        2.5 - 0.136,  # 90 (rear mount): the side wall
        (2.5 - 0.119) / s65,  # 130
        (2.5 - 0.237) / c15,  # 150: the back wall
        2.5 - 0.255,  # 170: the back wall
    ]
    # Sonar order: the front ring left to right (90 .. -90), then the rear ring right to left (-90
    # .. 90).
    got = both(PIONEER_3DX.sonar, world(size=5.0), (2.5, 2.5, 0.0))
    expected = front_left + front_left[::-1] + rear_left + rear_left[::-1]
    assert got == pytest.approx(expected, abs=1e-9)


def test_read_rejects_a_wrong_sized_output():
    sonar = FastSonar(COMPACT.sonar, world())
    with pytest.raises(ValueError, match="one entry per sonar"):
        sonar.read(1.0, 1.0, 0.0, np.zeros(3))


def test_make_sonar():
    assert isinstance(make_sonar("fast", COMPACT.sonar, world()), FastSonar)
    assert isinstance(make_sonar("reference", COMPACT.sonar, world()), PymunkSonar)
    with pytest.raises(ValueError, match="unknown sonar kind"):
        make_sonar("sampled", COMPACT.sonar, world())  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------------------
# Obstacle arrays and clearance


def test_obstacle_arrays_from_a_scenario():
    scenario = Scenario(
        obstacles=[Circle(x=1.0, y=2.0, radius_m=0.25), Square(x=3.0, y=3.0, side_m=0.4)],
        destination=Point(x=4.5, y=4.5),
        starts=Starts(regions=[Rect(x_min=0.2, y_min=0.2, x_max=0.8, y_max=0.8)]),
    )
    arrays = obstacle_arrays(scenario)
    np.testing.assert_array_equal(arrays.circles, [[1.0, 2.0, 0.25]])
    np.testing.assert_allclose(arrays.squares, [[2.8, 2.8, 3.2, 3.2]])
    assert (arrays.width, arrays.height) == (5.0, 5.0)
    with pytest.raises(ValueError):
        arrays.circles[0, 0] = 9.0  # shared by every sonar built on it, so read-only


def test_obstacle_arrays_validate():
    with pytest.raises(ValueError, match="radius"):
        ObstacleArrays(np.array([[1.0, 1.0, 0.0]]), np.zeros((0, 4)), 5, 5)
    with pytest.raises(ValueError, match="x_min <= x_max"):
        ObstacleArrays(np.zeros((0, 3)), np.array([[2.0, 1.0, 1.0, 2.0]]), 5, 5)


def test_nearest_clearance_hand_cases():
    empty = world(size=5.0)
    assert nearest_clearance(empty, 2.5, 2.5) == pytest.approx(2.5)
    assert nearest_clearance(empty, 0.3, 2.5) == pytest.approx(0.3)
    assert nearest_clearance(empty, -0.2, 2.5) == pytest.approx(-0.2)  # beyond a wall
    disc = world([(2.0, 2.0, 0.5)])
    assert nearest_clearance(disc, 3.0, 2.0) == pytest.approx(0.5)
    assert nearest_clearance(disc, 2.0, 2.0) == pytest.approx(-0.5)
    box = world(squares=[(1.0, 1.0, 2.0, 2.0)])
    assert nearest_clearance(box, 3.0, 3.0) == pytest.approx(math.sqrt(2))  # to the corner
    assert nearest_clearance(box, 2.5, 1.5) == pytest.approx(0.5)  # to a face
    assert nearest_clearance(box, 1.5, 1.5) == pytest.approx(-0.5)


@settings(max_examples=100, deadline=None)
@given(worlds(), st.floats(0.0, 5.0), st.floats(0.0, 5.0))
def test_nearest_clearance_matches_the_scenario_models(world_pose, x, y):
    obstacles, _ = world_pose
    expected = min(x, 5.0 - x, y, 5.0 - y)
    for cx, cy, r in obstacles.circles:
        expected = min(expected, Circle(x=cx, y=cy, radius_m=r).clearance(x, y))
    for x0, y0, x1, y1 in obstacles.squares:
        square = Square(x=(x0 + x1) / 2, y=(y0 + y1) / 2, side_m=x1 - x0)
        expected = min(expected, square.clearance(x, y))
    assert nearest_clearance(obstacles, x, y) == pytest.approx(expected, abs=1e-12)
