"""Scenarios: validation names the offending field, starts are drawn where allowed (presets: test_presets.py)."""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest
from pydantic import ValidationError

from sim import GoalSeekingPolicy, Scenario, Simulator, get_platform, load_preset
from sim.scenario import START_MARGIN_M


def valid() -> dict[str, Any]:
    """A small valid scenario: one disc in the middle, destination above it, one start pose below it."""
    return {
        "arena": {"width_m": 5.0, "height_m": 5.0},
        "obstacles": [{"shape": "circle", "x": 2.5, "y": 2.5, "radius_m": 0.3}],
        "destination": {"x": 2.5, "y": 4.0},
        "starts": {"poses": [{"label": "A", "x": 1.0, "y": 1.0, "heading_deg": 0.0}]},
    }


def with_changes(**changes: Any) -> dict[str, Any]:
    data = copy.deepcopy(valid())
    data.update(changes)
    return data


def pose(x: float, y: float) -> dict[str, Any]:
    return {"poses": [{"label": "A", "x": x, "y": y}]}


def region(x_min: float, y_min: float, x_max: float, y_max: float) -> dict[str, Any]:
    return {"regions": [{"x_min": x_min, "y_min": y_min, "x_max": x_max, "y_max": y_max}]}


def test_the_base_scenario_is_valid() -> None:
    # Every rejection below changes one thing in this scenario, so each fails for its own reason.
    s = Scenario.model_validate(valid())
    assert s.platform == "compact"
    assert s.steps == 600
    assert s.dt == pytest.approx(0.1)


INVALID = {
    "start pose inside an obstacle": (with_changes(starts=pose(2.5, 2.5)), ["starts.poses.0", "obstacles.0"]),
    # The centre is outside the disc but the 0.15 m body would overlap it.
    "start pose overlapping an obstacle": (with_changes(starts=pose(2.5, 2.1)), ["starts.poses.0", "obstacles.0"]),
    "start pose against a wall": (with_changes(starts=pose(0.1, 1.0)), ["starts.poses.0"]),
    "second start pose bad": (
        with_changes(starts={"poses": [{"label": "A", "x": 1, "y": 1}, {"label": "B", "x": 4.95, "y": 1}]}),
        ["starts.poses.1"],
    ),
    "destination outside the arena": (with_changes(destination={"x": 6.0, "y": 2.0}), ["destination"]),
    "destination on the wall": (with_changes(destination={"x": 0.0, "y": 2.0}), ["destination"]),
    "destination negative": (with_changes(destination={"x": -1.0, "y": 2.0}), ["destination.x"]),
    "destination inside an obstacle": (with_changes(destination={"x": 2.6, "y": 2.5}), ["destination", "obstacles.0"]),
    "negative arena width": (with_changes(arena={"width_m": -5.0, "height_m": 5.0}), ["arena.width_m"]),
    "zero arena height": (with_changes(arena={"width_m": 5.0, "height_m": 0.0}), ["arena.height_m"]),
    "negative obstacle radius": (
        with_changes(obstacles=[{"shape": "circle", "x": 2.5, "y": 2.5, "radius_m": -0.3}]),
        ["obstacles.0", "radius_m"],
    ),
    "negative square side": (
        with_changes(obstacles=[{"shape": "square", "x": 2.5, "y": 2.5, "side_m": -0.3}]),
        ["obstacles.0", "side_m"],
    ),
    "obstacle outside the arena": (
        with_changes(obstacles=[{"shape": "circle", "x": 7.0, "y": 2.5, "radius_m": 0.3}]),
        ["obstacles.0"],
    ),
    "unknown obstacle shape": (
        with_changes(obstacles=[{"shape": "triangle", "x": 2.5, "y": 2.5, "radius_m": 0.3}]),
        ["obstacles.0", "circle", "square"],
    ),
    "negative goal radius": (with_changes(goal_radius_m=-0.1), ["goal_radius_m"]),
    "unknown platform": (with_changes(platform="roomba"), ["platform", "roomba", "compact", "pioneer-3dx"]),
    "both start regions and poses": (
        with_changes(starts={**pose(1.0, 1.0), **region(0.5, 0.5, 1.5, 1.5)}),
        ["starts", "exactly one"],
    ),
    "neither start regions nor poses": (with_changes(starts={}), ["starts", "exactly one"]),
    # The whole region is covered by the disc.
    "start region with no room": (with_changes(starts=region(2.4, 2.4, 2.6, 2.6)), ["starts.regions.0", "room"]),
    "start region along a wall": (with_changes(starts=region(0.0, 0.5, 0.1, 4.5)), ["starts.regions.0", "room"]),
    "start region outside the arena": (with_changes(starts=region(4.0, 0.5, 6.0, 1.5)), ["starts.regions.0"]),
    "start region inverted": (with_changes(starts=region(1.5, 0.5, 0.5, 1.5)), ["starts.regions.0", "x_min"]),
    "ramp ending before it starts": (
        with_changes(noise={"kind": "ramp", "level": 0.05, "ramp_to": 0.1, "ramp_start": 900, "ramp_end": 800}),
        ["noise", "ramp_end"],
    ),
    "ramp of no length": (
        with_changes(noise={"kind": "ramp", "level": 0.05, "ramp_to": 0.1, "ramp_start": 900, "ramp_end": 900}),
        ["noise", "ramp_end"],
    ),
    "noise level above 100%": (with_changes(noise={"level": 1.5}), ["noise.level"]),
    "negative noise level": (with_changes(noise={"level": -0.05}), ["noise.level"]),
    "unknown noise kind": (with_changes(noise={"kind": "sine"}), ["noise.kind"]),
    "zero control rate": (with_changes(episode={"control_hz": 0}), ["episode.control_hz"]),
    "sonar cone of no width": (with_changes(sonar_cone_deg=0), ["sonar_cone_deg", "greater than 0"]),
    "sonar cone wider than a half turn": (with_changes(sonar_cone_deg=200), ["sonar_cone_deg", "less than or equal"]),
    "negative objective weight": (with_changes(objective={"alpha": -1}), ["objective.alpha"]),
    "unknown top-level field": (with_changes(obstacle_count=3), ["obstacle_count", "Extra inputs"]),
    "unknown nested field": (with_changes(arena={"width_m": 5, "height_m": 5, "depth_m": 1}), ["arena.depth_m"]),
    "missing destination": (
        {k: v for k, v in valid().items() if k != "destination"},
        ["destination", "Field required"],
    ),
}


@pytest.mark.parametrize("case", list(INVALID))
def test_an_invalid_scenario_is_rejected_naming_the_field(case: str) -> None:
    data, needles = INVALID[case]
    with pytest.raises(ValidationError) as err:
        Scenario.model_validate(data)
    text = str(err.value)
    for needle in needles:
        assert needle in text, f"{case}: {needle!r} not in\n{text}"


def test_start_pose_room_depends_on_the_platform() -> None:
    # 0.2 m of clearance from the disc: room for the compact robot (radius 0.15), not for the Pioneer (0.37).
    data = with_changes(starts=pose(2.5, 2.5 - 0.3 - 0.2), destination={"x": 1.0, "y": 4.0})
    Scenario.model_validate(data)
    with pytest.raises(ValidationError, match=r"starts\.poses\.0"):
        Scenario.model_validate({**data, "platform": "pioneer-3dx"})


def test_a_scenario_may_set_the_sonar_cone_and_the_robot_senses_with_it() -> None:
    base = Scenario.model_validate(valid())
    assert base.robot() == get_platform("compact")  # left out: the platform's own ring
    narrow = Scenario.model_validate(with_changes(sonar_cone_deg=20.0))
    robot = narrow.robot()
    assert robot.sonar.cone_deg == 20.0 and robot.sonar.sonars == get_platform("compact").sonar.sonars
    assert get_platform("compact").sonar.cone_deg == 45.0  # the registry's platform is untouched

    def first_readings(scenario: Scenario) -> np.ndarray:
        sim = Simulator(scenario)
        rng = np.random.default_rng(3)
        return sim.run_episode(GoalSeekingPolicy(), rng, start=sim.starts.sample(rng), record=True).trajectory.sonar[0]

    # From the start pose below the disc, a 20 degree cone sees less of it than the 45 degree one: some sonar reads
    # farther, none nearer.
    wide, thin = first_readings(base), first_readings(narrow)
    assert np.all(thin >= wide - 1e-9) and np.any(thin > wide + 1e-3)


def test_validation_errors_are_value_errors() -> None:
    # Callers that only know ValueError (the CLI) still catch them.
    with pytest.raises(ValueError, match="destination"):
        Scenario.model_validate(with_changes(destination={"x": 6.0, "y": 2.0}))


# -- where episodes start ----------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["no-obstacles", "fence", "dense", "density"])
def test_drawn_starts_lie_in_a_region_with_room(name: str) -> None:
    s = load_preset(name) if name != "density" else load_preset(name, obstacles=20)
    sim = Simulator(s)
    needed = get_platform(s.platform).radius_m + START_MARGIN_M
    rng = np.random.default_rng(7)
    headings = []
    for _ in range(300):
        sim.reset(rng)
        st = sim.start
        assert any(r.x_min <= st.x <= r.x_max and r.y_min <= st.y <= r.y_max for r in s.starts.regions)
        assert s.clearance(st.x, st.y) >= needed - 1e-9
        assert -180.0 <= st.heading_deg < 180.0
        headings.append(st.heading_deg)
    # "random heading": the draws cover the circle rather than sitting on one value
    assert np.ptp(headings) > 300


def test_lab_starts_are_its_labelled_poses() -> None:
    s = load_preset("lab")
    sim = Simulator(s)
    poses = {p.label: p for p in s.starts.poses}
    rng = np.random.default_rng(3)
    seen = set()
    for _ in range(100):
        sim.reset(rng)
        st = sim.start
        p = poses[st.label]
        assert (st.x, st.y) == (p.x, p.y)
        seen.add(st.label)
    assert seen == set(poses)
    with pytest.raises(ValueError, match="A, B, C, D, E"):
        sim.starts.pose("Z", rng)


def test_a_start_pose_heading_is_kept_when_given() -> None:
    s = Scenario.model_validate(valid())
    sim = Simulator(s)
    sim.reset(np.random.default_rng(0))
    assert sim.start.heading_deg == 0.0
    x, y, h = sim.pose
    assert (x, y) == (1.0, 1.0)
    assert math.isclose(h, 0.0)
