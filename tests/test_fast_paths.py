"""The episode loop's fast paths give the same numbers as the plain code they replace, bit for bit.

Each shortcut in the hot loop (benchmarks/episode_throughput.py) claims equality, not closeness, with a
simpler formulation; these tests hold it to that, on edge cases and on many random inputs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.drive import FORWARD_CONE_RAD, TURN_TIME_S, Drive, speed_from_quality
from sim.episode import Simulator
from sim.geometry import obstacle_arrays
from sim.goal_seeking import GoalSeekingPolicy
from sim.physics import World
from sim.platform import COMPACT, PIONEER_3DX
from sim.presets import load_preset
from sim.recovery import _mean
from sim.scenario import START_MARGIN_M, Starts
from sim.sonar import ClearanceQuery, _part_clearance, nearest_clearance
from sim.starts import StartSampler
from sim.state import _fill

PRESETS = ["dense", "fence", "lab", "no-obstacles"]


def same(a: float, b: float) -> bool:
    """Equal as floats, zero signs included."""
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


def test_heading_differences_are_the_modulo_formula_exactly() -> None:
    rng = np.random.default_rng(0)
    readings = rng.uniform(0.0, 4.0, 8)
    path_sonar = np.repeat(np.arange(8), 45).astype(np.int64)
    sonar, distance, heading = np.zeros(8), np.zeros(360), np.zeros(360)
    edges = [-180.0, 180.0, 0.0, -0.0, 90.0, -90.0, 5e-324, -5e-324, 1e-300]
    edges += [math.nextafter(-180.0, 0.0), math.nextafter(180.0, 0.0), 179.99999999999997]
    outside = [math.nextafter(180.0, 1e3), math.nextafter(-180.0, -1e3), 400.0, -1234.5]  # the general path
    for b in edges + outside + rng.uniform(-180.0, 180.0, 3000).tolist():
        _fill(readings, path_sonar, b, sonar, distance, heading)
        expected = [(i - b + 180.0) % 360.0 - 180.0 for i in range(360)]
        assert all(same(h, e) for h, e in zip(heading.tolist(), expected, strict=True)), b
    assert np.array_equal(sonar, readings)
    assert np.array_equal(distance, readings[path_sonar])


@pytest.mark.parametrize("name", PRESETS)
def test_the_clearance_query_is_nearest_clearance_and_names_the_nearest_part(name: str) -> None:
    obstacles = obstacle_arrays(load_preset(name))
    query = ClearanceQuery(obstacles)
    args = (obstacles.circles, obstacles.squares, obstacles.width, obstacles.height)
    n_parts = 4 + len(obstacles.circles) + len(obstacles.squares)
    rng = np.random.default_rng(1)
    for _ in range(2000):
        x = float(rng.uniform(-0.2, obstacles.width + 0.2))
        y = float(rng.uniform(-0.2, obstacles.height + 0.2))
        clearance, nearest, second = query.nearest(x, y)
        parts = sorted(_part_clearance(*args, x, y, k) for k in range(n_parts))
        assert clearance == nearest_clearance(obstacles, x, y)
        assert clearance == _part_clearance(*args, x, y, nearest) == parts[0]
        assert second == parts[1]


@pytest.mark.parametrize("name", PRESETS)
def test_the_worlds_parts_are_numbered_as_the_clearance_query_numbers_them(name: str) -> None:
    scenario = load_preset(name)
    world = World(scenario, COMPACT)
    obstacles = obstacle_arrays(scenario)
    w, h = obstacles.width, obstacles.height
    walls = [((0.0, h), (0.0, 0.0)), ((w, 0.0), (w, h)), ((0.0, 0.0), (w, 0.0)), ((w, h), (0.0, h))]
    for part, (a, b) in zip(world.parts[:4], walls, strict=True):
        assert (tuple(part.a), tuple(part.b)) == (a, b)
    circles = world.parts[4 : 4 + len(obstacles.circles)]
    squares = world.parts[4 + len(obstacles.circles) :]
    assert [[*c.offset, c.radius] for c in circles] == obstacles.circles.tolist()
    boxes = np.array([(s.bb.left, s.bb.bottom, s.bb.right, s.bb.top) for s in squares]).reshape(-1, 4)
    np.testing.assert_allclose(boxes, obstacles.squares, atol=1e-12)


@pytest.mark.parametrize("name", ["dense", "fence", "lab"])
def test_asking_only_the_nearest_part_about_contact_agrees_with_the_space_query(
    name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    checked = {"pair": 0, "touching": 0}
    plain = World.contact_bearing

    def both(self, pose=None, only=None):
        answer = plain(self, pose, only)
        assert answer == plain(self, pose)  # the space-wide query, which the shortcut must equal
        checked["pair"] += only is not None
        checked["touching"] += answer is not None
        return answer

    monkeypatch.setattr(World, "contact_bearing", both)
    sim = Simulator(load_preset(name), engine="reference")  # the native engine has the shortcut in C
    for seed in range(6):  # heads for the goal at full speed: recovery has plenty to do
        sim.run_episode(GoalSeekingPolicy(), np.random.default_rng(seed), noise_level=0.05 * (seed % 2))
    assert checked["pair"] > 50 and checked["touching"] > 20


def test_the_drive_clamps_are_min_and_max() -> None:
    def plan(d: Drive, path_rad: float, speed: float) -> tuple[float, float]:  # with the builtins
        omega = max(-d.max_turn, min(d.max_turn, path_rad / TURN_TIME_S))
        target = speed * math.cos(path_rad) if abs(path_rad) < FORWARD_CONE_RAD else 0.0
        return min(target, d.max_speed - abs(omega) * d.half_axle), omega

    def limit(d: Drive, target: float) -> float:
        v = d.v
        v = min(target, v + d.accel_step) if target >= v else max(target, v - d.decel_step)
        return max(0.0, v)

    rng = np.random.default_rng(2)
    for platform in (COMPACT, PIONEER_3DX):
        drive = Drive(platform, 0.1)
        for _ in range(5000):
            path = float(rng.choice([rng.uniform(-math.pi, math.pi), 0.0, -0.0, math.pi, math.pi / 2]))
            speed = float(rng.choice([rng.uniform(0.0, platform.max_speed_mps), 0.0, platform.max_speed_mps]))
            target, omega = drive.plan(path, speed)
            expected_target, expected_omega = plan(drive, path, speed)
            assert same(target, expected_target) and same(omega, expected_omega)
            expected_v = limit(drive, target)
            assert same(drive.limit(target), expected_v)
    for q in [-1.0, -0.0, 0.0, 0.3, 0.9, 0.95, 1.0, math.nan, *rng.uniform(-0.5, 1.5, 500).tolist()]:
        expected = 0.5 * min(1.0, max(0.0, q) / 0.9)
        assert same(speed_from_quality(q, 0.5, 0.9), expected)


def test_the_recovery_mean_is_ndarray_mean() -> None:
    rng = np.random.default_rng(3)
    for n in range(0, 17):
        for _ in range(200):
            readings = rng.uniform(0.0, 5.0, 16) * rng.choice([1e-3, 1.0, 1e3])
            indices = np.sort(rng.choice(16, size=n, replace=False))
            expected = readings[indices].mean() if n else 0.0
            assert _mean(readings, indices) == expected


@pytest.mark.parametrize("n_regions", [1, 2, 3, 7])
def test_the_start_regions_draw_is_generator_choice(n_regions: int) -> None:
    """StartSampler draws its region with one rng.random() and a cumulative distribution built once: the same
    region and the same generator state after as rng.choice(n, p=weights), which builds it on every call."""
    rng = np.random.default_rng(n_regions)
    edges = np.sort(rng.uniform(0.4, 4.6, size=(n_regions, 2)), axis=1)
    regions = [
        {"x_min": float(a), "x_max": float(b), "y_min": 0.4, "y_max": 0.4 + float(rng.choice([1e-3, 0.5, 1.7]))}
        for a, b in edges
    ]
    scenario = load_preset("no-obstacles").model_copy(update={"starts": Starts(regions=regions)})
    sampler = Simulator(scenario, engine="reference").starts
    assert sampler._cdf is not None
    for seed in range(3000):
        mine, theirs = np.random.default_rng(seed), np.random.default_rng(seed)
        assert sampler._region(mine) == int(theirs.choice(n_regions, p=sampler.weights))
        assert mine.bit_generator.state == theirs.bit_generator.state
    for seed in range(200):  # whole draws, and the tries after a start too close to a wall
        mine, theirs = np.random.default_rng(seed), np.random.default_rng(seed)
        plain = StartSampler(scenario, sampler.obstacles, sampler.needed - START_MARGIN_M)
        plain._cdf = None
        assert sampler.sample(mine) == plain.sample(theirs)
        assert mine.bit_generator.state == theirs.bit_generator.state
