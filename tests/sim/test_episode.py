"""Whole episodes: no body in obstacles, determinism, equation 1 by hand, the drive's limits, recovery, the end rule."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator

import numpy as np
import pytest

from learners.algorithms.random_driver import RandomPolicy
from sim import EpisodeResult, GoalSeekingPolicy, PathQualityPolicy, Scenario, Simulator, Trajectory, load_preset
from sim.platform import Platform
from sim.scenario import Square

PENETRATION_TOL_M = 0.01
EPS = 1e-9


def policy_for(kind: str, seed: int) -> PathQualityPolicy:
    return GoalSeekingPolicy() if kind == "goal-seeking" else RandomPolicy(np.random.default_rng(10_000 + seed))


# -- geometry oracles, independent of the simulator's own clearance kernel and of pymunk ------------------


def box_corners(platform: Platform, poses: np.ndarray) -> np.ndarray:
    """(N, 4, 2) world corners of a box footprint at each pose (x, y, heading)."""
    local = np.array(platform.box_corners())
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    x = poses[:, 0:1] + c * local[:, 0] - s * local[:, 1]
    y = poses[:, 1:2] + s * local[:, 0] + c * local[:, 1]
    return np.stack([x, y], axis=-1)


def box_square_depth(corners: np.ndarray, poses: np.ndarray, sq: Square) -> np.ndarray:
    """Separating-axis penetration depth of the rotated body box into an axis-aligned square (<= 0: apart)."""
    sq_corners = np.array(sq.corners())
    h = poses[:, 2]
    axes = [
        np.broadcast_to([1.0, 0.0], (len(poses), 2)),
        np.broadcast_to([0.0, 1.0], (len(poses), 2)),
        np.stack([np.cos(h), np.sin(h)], axis=1),
        np.stack([-np.sin(h), np.cos(h)], axis=1),
    ]
    depth = np.full(len(poses), np.inf)
    for ax in axes:
        pa = np.einsum("nkd,nd->nk", corners, ax)
        pb = sq_corners @ ax.T  # (4, N)
        overlap = np.minimum(pa.max(1), pb.max(0)) - np.maximum(pa.min(1), pb.min(0))
        depth = np.minimum(depth, overlap)
    return depth


def penetration(scenario: Scenario, platform: Platform, poses: np.ndarray) -> np.ndarray:
    """How deep the body reaches into an obstacle or through a wall at each pose (negative: clear of all)."""
    if platform.footprint == "circle":
        return platform.radius_m - np.array([scenario.clearance(x, y) for x, y, _ in poses])
    corners = box_corners(platform, poses)
    w, h = scenario.arena.width_m, scenario.arena.height_m
    depth = np.max(
        [-corners[..., 0].min(1), -corners[..., 1].min(1), corners[..., 0].max(1) - w, corners[..., 1].max(1) - h],
        axis=0,
    )
    for ob in scenario.obstacles:
        assert isinstance(ob, Square), "the lab has only square obstacles"
        depth = np.maximum(depth, box_square_depth(corners, poses, ob))
    return depth


def test_the_penetration_oracle_on_hand_cases() -> None:
    lab = load_preset("lab")
    pioneer = Simulator(lab).platform
    box = lab.obstacles[2]  # centred at (3.4, 3.0), side 0.3556
    half = box.side_m / 2
    # nose (0.21 m ahead of the centre) 2 cm into the box's left face, heading +x
    poses = np.array([[3.4 - half - 0.21 + 0.02, 3.0, 0.0], [3.4 - half - 0.21 - 0.02, 3.0, 0.0], [1.0, 1.0, 0.3]])
    np.testing.assert_allclose(penetration(lab, pioneer, poses)[:2], [0.02, -0.02], atol=1e-12)
    assert penetration(lab, pioneer, poses)[2] < 0
    # tail (0.301 m behind) 3 cm through the left wall
    np.testing.assert_allclose(penetration(lab, pioneer, np.array([[0.271, 3.0, 0.0]])), [0.03], atol=1e-12)
    dense = load_preset("dense")
    compact = Simulator(dense).platform
    ob = dense.obstacles[0]
    at = np.array([[ob.x + ob.radius_m + 0.15 - 0.005, ob.y, 0.0]])
    np.testing.assert_allclose(penetration(dense, compact, at), [0.005], atol=1e-12)


# -- many episodes, run once per module ----------------------------------------------------------------

BATCH = {"fence": 20, "dense": 20, "lab": 20, "no-obstacles": 6}


@dataclasses.dataclass
class Episode:
    preset: str
    policy: str
    seed: int
    noise: float
    scenario: Scenario
    platform: Platform
    result: EpisodeResult


@pytest.fixture(scope="module")
def episodes() -> list[Episode]:
    out = []
    for preset, n in BATCH.items():
        scenario = load_preset(preset)
        sim = Simulator(scenario)
        for kind in ("goal-seeking", "random"):
            for seed in range(n):
                r = sim.run_episode(policy_for(kind, seed), np.random.default_rng(seed), record=True)
                out.append(Episode(preset, kind, seed, 0.0, scenario, sim.platform, r))
    noisy = load_preset("dense-noise")
    sim = Simulator(noisy)
    for seed in range(10):
        r = sim.run_episode(GoalSeekingPolicy(), np.random.default_rng(seed), noise_level=0.1, record=True)
        out.append(Episode("dense-noise", "goal-seeking", seed, 0.1, noisy, sim.platform, r))
    return out


def test_the_body_never_sinks_into_an_obstacle_or_a_wall(episodes: list[Episode]) -> None:
    worst: dict[str, tuple[float, str]] = {}
    for e in episodes:
        depth = penetration(e.scenario, e.platform, e.result.trajectory.true_pose)
        k = int(np.argmax(depth))
        where = f"{e.policy} seed {e.seed} step {k} pose {np.round(e.result.trajectory.true_pose[k], 3).tolist()}"
        if depth[k] > worst.get(e.preset, (-np.inf, ""))[0]:
            worst[e.preset] = (float(depth[k]), where)
    bad = {p: w for p, w in worst.items() if w[0] > PENETRATION_TOL_M}
    assert not bad, f"penetration beyond {PENETRATION_TOL_M} m: {bad}"


@pytest.mark.parametrize("platform", ["compact", "pioneer-3dx"])
def test_driving_head_on_into_a_wall_does_not_sink_into_it(platform: str, open_world, fixed) -> None:
    s = open_world((2.5, 1.5, -90.0), (2.5, 4.0), platform=platform, episode={"duration_s": 10.0})
    sim = Simulator(s)
    r = sim.run_episode(fixed(0), np.random.default_rng(0), record=True)
    assert r.collision_time_s > 0
    depth = penetration(s, sim.platform, r.trajectory.true_pose)
    assert depth.max() <= PENETRATION_TOL_M, f"{platform}: {depth.max():.3f} m into the wall at step {depth.argmax()}"


def test_objective_never_beats_a_straight_full_speed_run(episodes: list[Episode]) -> None:
    for e in episodes:
        if e.noise == 0.0:  # noise on the commands may drive faster than v_max
            assert e.result.objective <= EPS, (e.preset, e.policy, e.seed)


def test_result_bookkeeping_matches_the_trajectory(episodes: list[Episode]) -> None:
    for e in episodes:
        r, t, s = e.result, e.result.trajectory, e.scenario
        label = (e.preset, e.policy, e.seed)
        n = r.steps
        n_sonar = len(e.platform.sonar.sonars)
        assert t.true_pose.shape == t.estimated_pose.shape == (n + 1, 3)
        assert t.sonar.shape == (n, n_sonar)
        assert t.quality.shape == (n, 360)
        assert t.path.shape == t.speed.shape == t.recovering.shape == t.contact.shape == (n,)
        assert t.dt == s.dt
        assert tuple(t.true_pose[0]) == (r.start.x, r.start.y, math.radians(r.start.heading_deg))
        assert tuple(t.true_pose[-1]) == r.end
        steps = np.hypot(*np.diff(t.true_pose[:, :2], axis=0).T)
        assert r.path_length_m == pytest.approx(steps.sum(), abs=1e-9), label
        assert r.time_s == pytest.approx(n * s.dt)
        assert r.recovery_time_s == pytest.approx(t.recovering.sum() * s.dt)
        assert r.contact_time_s == pytest.approx(t.contact.sum() * s.dt)
        assert r.collision_time_s == pytest.approx((t.recovering | t.contact).sum() * s.dt)
        assert max(r.recovery_time_s, r.contact_time_s) <= r.collision_time_s <= r.time_s + EPS
        # the chosen path has the greatest recorded quality (up to the recording's float32 rounding, which can
        # tie neighbours), at the speed F gives its quality
        chosen = t.quality[np.arange(n), t.path.astype(int)]
        assert np.all(chosen >= t.quality.max(axis=1) - 1e-6), label
        q = t.quality[np.arange(n), t.path].astype(np.float64)
        v_max = e.platform.max_speed_mps
        f = s.speed_map  # the platform's speed map unless the scenario sets one (the Pioneer's is tuned)
        top = v_max * f.top_speed_fraction
        np.testing.assert_allclose(t.speed, top * np.minimum(1.0, np.maximum(q, 0) / f.full_speed_quality), atol=1e-6)
        # equation 1 from its terms
        w, terms = s.objective, r.terms
        assert terms.t_collision == r.collision_time_s
        assert terms.d_actual == pytest.approx(r.path_length_m + r.remaining_m)
        assert terms.t_actual == pytest.approx(r.time_s + r.remaining_m / v_max)
        assert terms.t_best == pytest.approx(terms.d_best / v_max)
        expected = (
            w.alpha * (terms.d_best - terms.d_actual)
            + w.beta * (terms.t_best - terms.t_actual)
            - w.gamma * terms.t_collision
        )
        assert r.objective == pytest.approx(expected, abs=1e-9)


def test_the_episode_ends_on_entering_the_goal_circle_or_at_t_epi(episodes: list[Episode]) -> None:
    reached = 0
    for e in episodes:
        r, s = e.result, e.scenario
        gx, gy = s.destination.x, s.destination.y
        d = np.hypot(r.trajectory.true_pose[:, 0] - gx, r.trajectory.true_pose[:, 1] - gy)
        assert np.all(d[:-1] > s.goal_radius_m), "the episode went on inside the goal circle"
        assert r.reached == (d[-1] <= s.goal_radius_m)
        if r.reached:
            reached += 1
            assert r.steps <= s.steps
            assert r.remaining_m == 0.0
        else:
            assert r.steps == s.steps
            assert r.remaining_m == pytest.approx(d[-1] - s.goal_radius_m)
        straight = math.hypot(r.start.x - gx, r.start.y - gy) - s.goal_radius_m
        assert r.terms.d_best == pytest.approx(straight)
    assert reached >= 20  # goal-seeking gets there in the open and in most obstacle fields


def free_motion(e: Episode) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per step: forward speed, turn rate and whether nothing was within reach during the step.

    Where nothing is within reach the motion is the drive's alone (no contact pushed the body), so those are
    the steps on which to check the drive's limits.
    """
    p, t, s = e.platform, e.result.trajectory, e.scenario
    reach = max(math.hypot(x, y) for x, y in p.box_corners()) if p.footprint == "box" else p.radius_m
    free = np.array([s.clearance(x, y) for x, y, _ in t.true_pose[:-1]]) - reach
    v = np.hypot(*np.diff(t.true_pose[:, :2], axis=0).T) / s.dt
    w = np.abs(np.diff(t.true_pose[:, 2])) / s.dt
    return v, w, free > 0.15


def noise_free(episodes: list[Episode]) -> list[Episode]:
    return [e for e in episodes if e.noise == 0.0]  # noise on the commands may drive beyond the limits


def test_the_drive_keeps_to_top_speed_and_turn_rate(episodes: list[Episode]) -> None:
    checked = 0
    for e in noise_free(episodes):
        v, w, far = free_motion(e)
        assert np.all(v[far] <= e.platform.max_speed_mps + EPS), (e.preset, e.policy, e.seed)
        assert np.all(w[far] <= e.platform.max_turn_rate + EPS), (e.preset, e.policy, e.seed)
        checked += int(far.sum())
    assert checked > 5000


def test_the_drive_keeps_to_the_acceleration_limits(episodes: list[Episode]) -> None:
    for e in noise_free(episodes):
        p, dt = e.platform, e.scenario.dt
        v, _, far = free_motion(e)
        both = far[1:] & far[:-1]
        dv = np.diff(v)[both]
        assert np.all(dv <= p.accel_mps2 * dt + EPS), (e.preset, e.policy, e.seed, dv.max())
        assert np.all(dv >= -p.decel_mps2 * dt - EPS), (e.preset, e.policy, e.seed, dv.min())
        if far[0]:  # from rest at the start
            assert v[0] <= p.accel_mps2 * dt + EPS


def test_both_wheels_stay_within_top_speed(episodes: list[Episode]) -> None:
    # Differential drive: the outer wheel runs at v + |omega| * axle / 2 (sim/drive.py's own rule).
    worst: dict[str, float] = {}
    for e in noise_free(episodes):
        v, w, far = free_motion(e)
        outer = (v + w * e.platform.axle_width_m / 2)[far] / e.platform.max_speed_mps
        worst[e.preset] = max(worst.get(e.preset, 0.0), float(outer.max(initial=0.0)))
    assert all(x <= 1 + EPS for x in worst.values()), f"outer wheel speed / top speed: {worst}"


def test_a_sharp_turn_at_full_speed_keeps_the_wheels_within_top_speed(open_world, scripted) -> None:
    # 10 steps straight at full speed, then the path 80 degrees to the left.
    s = open_world((1.0, 2.5, 0.0), (4.5, 4.5), episode={"duration_s": 2.0})
    sim = Simulator(s)
    r = sim.run_episode(scripted(lambda k: (0, 1.0) if k < 10 else (80, 1.0)), np.random.default_rng(0), record=True)
    t = r.trajectory
    v = np.hypot(*np.diff(t.true_pose[:, :2], axis=0).T) / s.dt
    w = np.abs(np.diff(t.true_pose[:, 2])) / s.dt
    assert v[9] == pytest.approx(0.5)
    outer = v + w * sim.platform.axle_width_m / 2
    assert outer.max() <= 0.5 + EPS, f"outer wheel at {outer.max():.3f} m/s (step {outer.argmax()}), top speed 0.5"


# -- determinism ----------------------------------------------------------------------------------------


def assert_same_episode(a: EpisodeResult, b: EpisodeResult) -> None:
    assert a == b
    for f in dataclasses.fields(Trajectory):
        x, y = getattr(a.trajectory, f.name), getattr(b.trajectory, f.name)
        assert np.array_equal(x, y), f"trajectory.{f.name} differs"


def run(scenario: Scenario, kind: str, seed: int, noise: float, sim: Simulator | None = None) -> EpisodeResult:
    sim = sim or Simulator(scenario)
    return sim.run_episode(policy_for(kind, seed), np.random.default_rng(seed), noise_level=noise, record=True)


CASES = [
    ("dense", "goal-seeking", 0.0),
    ("dense", "random", 0.05),
    ("fence", "goal-seeking", 0.1),
    ("lab", "random", 0.05),
]


@pytest.mark.parametrize(("preset", "kind", "noise"), CASES)
def test_same_scenario_and_seed_give_a_bit_identical_episode(preset: str, kind: str, noise: float) -> None:
    s = load_preset(preset)
    for seed in (1, 2):
        assert_same_episode(run(s, kind, seed, noise), run(s, kind, seed, noise))


@pytest.mark.parametrize(("preset", "kind", "noise"), CASES)
def test_different_seeds_give_different_episodes(preset: str, kind: str, noise: float) -> None:
    s = load_preset(preset)
    a, b = run(s, kind, 1, noise), run(s, kind, 2, noise)
    assert a.trajectory.true_pose.shape != b.trajectory.true_pose.shape or not np.array_equal(
        a.trajectory.true_pose, b.trajectory.true_pose
    )
    assert a != b


def test_noise_changes_the_episode() -> None:
    s = load_preset("dense")
    assert run(s, "goal-seeking", 4, 0.0) != run(s, "goal-seeking", 4, 0.05)


@pytest.mark.parametrize(("preset", "kind", "noise"), CASES)
def test_a_reused_simulator_gives_the_same_episode_as_a_fresh_one(preset: str, kind: str, noise: float) -> None:
    # A training run reuses one Simulator for thousands of episodes: nothing may carry over between them.
    s = load_preset(preset)
    sim = Simulator(s)
    for seed in range(12):
        reused = run(s, kind, seed, noise, sim)
        assert_same_episode(reused, run(s, kind, seed, noise))


def stepper(sim: Simulator, policy: PathQualityPolicy, seed: int, noise: float) -> Iterator[None]:
    state = sim.reset(np.random.default_rng(seed), noise)
    sim.record()
    policy.begin_episode()
    q = np.zeros(360)
    while not sim.done:
        path, quality = policy.choose_path(state, q)
        state = sim.step(path, quality, q)
        yield


def test_two_simulators_stepped_in_turn_match_each_run_alone() -> None:
    jobs = [("dense", "random", 3, 0.05), ("fence", "goal-seeking", 5, 0.05), ("lab", "random", 1, 0.1)]
    sims = [Simulator(load_preset(p)) for p, *_ in jobs]
    gens = [
        stepper(sim, policy_for(kind, seed), seed, noise)
        for sim, (_, kind, seed, noise) in zip(sims, jobs, strict=False)
    ]
    live = list(gens)
    while live:
        for g in list(live):
            if next(g, StopIteration) is StopIteration:
                live.remove(g)
    for sim, (preset, kind, seed, noise) in zip(sims, jobs, strict=True):
        assert_same_episode(sim.result(), run(load_preset(preset), kind, seed, noise))


def test_stepping_by_hand_equals_run_episode() -> None:
    s = load_preset("dense")
    sim = Simulator(s)
    for _ in stepper(sim, policy_for("random", 6), 6, 0.05):
        pass
    assert_same_episode(sim.result(), run(s, "random", 6, 0.05))


# -- equation 1 by hand ---------------------------------------------------------------------------------

WEIGHTS = {"alpha": 2.0, "beta": 0.25, "gamma": 3.0}


def straight_run(start: float, goal: float, v_max: float, accel: float, dt: float) -> tuple[int, float]:
    """Steps and distance of a run from rest along a line at full throttle until within 0.25 m of the goal."""
    v = s = 0.0
    k = 0
    while goal - start - s > 0.25:
        v = min(v_max, v + accel * dt)
        s += v * dt
        k += 1
    return k, s


@pytest.mark.parametrize(
    ("start", "destination", "steps", "path"),
    [((1.02, 1.0, 0.0), (4.0, 1.0), 57, 2.75), ((1.0, 1.0, 45.0), (3.5, 3.5), 68, 3.30)],
)
def test_objective_of_a_straight_run_equals_the_hand_computed_value(
    start, destination, steps: int, path: float, open_world, fixed
) -> None:
    s = open_world(start, destination, objective=WEIGHTS)
    sim = Simulator(s)
    r = sim.run_episode(fixed(0), np.random.default_rng(0), record=True)
    d0 = math.dist(start[:2], destination)
    d_best = d0 - 0.25
    # 0.5 m/s reached after 5 steps at 1 m/s^2 (0.15 m), then 5 cm a step
    k, travelled = straight_run(0.0, d0, 0.5, 1.0, 0.1)
    assert (k, round(travelled, 9)) == (steps, path)
    assert r.reached
    assert r.steps == steps
    assert r.path_length_m == pytest.approx(path, abs=1e-9)
    assert r.collision_time_s == 0.0
    t = r.trajectory
    np.testing.assert_allclose(t.true_pose[:, 2], math.radians(start[2]), atol=1e-12)
    expected = 2.0 * (d_best - path) + 0.25 * (d_best / 0.5 - steps * 0.1)
    assert r.objective == pytest.approx(expected, abs=1e-9)
    assert r.terms.d_best == pytest.approx(d_best)
    assert r.terms.t_best == pytest.approx(d_best / 0.5)
    assert r.terms.t_actual == pytest.approx(steps * 0.1)
    assert r.terms.d_actual == pytest.approx(path)


def test_default_weights_on_the_straight_run(open_world, fixed) -> None:
    # alpha 1, beta 0.5, gamma 1: (2.73 - 2.75) + 0.5 (5.46 - 5.7) = -0.14
    s = open_world((1.02, 1.0, 0.0), (4.0, 1.0))
    r = Simulator(s).run_episode(fixed(0), np.random.default_rng(0))
    assert r.objective == pytest.approx(-0.14, abs=1e-9)


def test_turning_in_place_for_ever_scores_the_time_out_formula(open_world, fixed) -> None:
    s = open_world((1.0, 1.0, 0.0), (4.0, 1.0), objective=WEIGHTS)
    sim = Simulator(s)
    r = sim.run_episode(fixed(180), np.random.default_rng(0), record=True)
    assert not r.reached
    assert r.steps == 600
    assert r.path_length_m == pytest.approx(0.0, abs=1e-12)
    assert r.end[:2] == pytest.approx((1.0, 1.0), abs=1e-12)
    assert abs(r.end[2]) > 100  # it did turn: 180 deg/s for a minute
    remaining = 3.0 - 0.25
    assert r.remaining_m == pytest.approx(remaining)
    assert r.terms.d_actual == pytest.approx(0.0 + remaining)
    assert r.terms.t_actual == pytest.approx(60.0 + remaining / 0.5)
    # d_actual = d_best, so only the time term: beta (t_best - t_epi - remaining / v_max) = -beta t_epi
    assert r.objective == pytest.approx(-0.25 * 60.0, abs=1e-9)


def test_stopping_short_off_to_the_side_scores_path_plus_remaining(open_world, scripted) -> None:
    # Facing +y with the destination 3 m along +x: 20 steps of full throttle, then brake and stand.
    s = open_world((1.0, 1.0, 90.0), (4.0, 1.0), objective=WEIGHTS, episode={"duration_s": 10.0})
    sim = Simulator(s)
    policy = scripted(lambda k: (0, 1.0 if k < 20 else 0.0))
    r = sim.run_episode(policy, np.random.default_rng(0), record=True)
    # up 0.1 .. 0.5 m/s (0.15 m), 15 steps at 0.5 (0.75 m), braking 0.4 .. 0 (0.10 m): 1.0 m
    assert r.path_length_m == pytest.approx(1.0, abs=1e-9)
    assert r.end[:2] == pytest.approx((1.0, 2.0), abs=1e-9)
    assert not r.reached and r.steps == 100
    remaining = math.hypot(3.0, 1.0) - 0.25
    d_best = 3.0 - 0.25
    assert r.remaining_m == pytest.approx(remaining, abs=1e-9)
    expected = 2.0 * (d_best - (1.0 + remaining)) + 0.25 * (d_best / 0.5 - (10.0 + remaining / 0.5))
    assert r.objective == pytest.approx(expected, abs=1e-9)
    assert r.objective == pytest.approx(-4.9057, abs=1e-4)


# -- collision recovery -----------------------------------------------------------------------------------


def test_driving_into_a_wall_is_charged_as_collision_time(open_world, fixed) -> None:
    s = open_world((2.5, 1.5, -90.0), (2.5, 4.0), objective=WEIGHTS, episode={"duration_s": 10.0})
    sim = Simulator(s)
    r = sim.run_episode(fixed(0), np.random.default_rng(0), record=True)
    t = r.trajectory
    platform = sim.platform
    assert r.recovery_time_s > 0
    first = int(np.argmax(t.recovering))
    # it takes over once the nose sonar (sonar 0 of the compact ring) reads under the stop distance plus the
    # braking distance at the speed it was driving, not before
    braking = t.speed**2 / (2 * platform.decel_mps2)  # the speed map's speed: at most the drive's
    assert t.sonar[first - 1, 0] < platform.stop_distance_m + braking[first - 1]
    assert t.sonar[first - 1, 0] >= platform.stop_distance_m  # early enough to brake before the stop distance
    assert np.all(t.sonar[: first - 1, 0] >= platform.stop_distance_m)
    assert not t.contact[:first].any(), "touched the wall before recovery took over"
    # while recovering the robot brakes and turns, at the full rate once it has stopped (before, the outer
    # wheel's top speed caps the turn)
    turning = np.abs(np.diff(t.true_pose[:, 2]))[t.recovering]
    moved = np.hypot(*np.diff(t.true_pose[:, :2], axis=0).T)[t.recovering]
    assert np.all(turning <= platform.max_turn_rate * s.dt * (1 + 1e-9))
    np.testing.assert_allclose(turning[moved < 1e-12], platform.max_turn_rate * s.dt, rtol=1e-9)
    assert (moved < 1e-12).sum() >= 1
    assert r.collision_time_s == pytest.approx((t.recovering | t.contact).sum() * s.dt)
    terms = r.terms
    expected = 2.0 * (terms.d_best - terms.d_actual) + 0.25 * (terms.t_best - terms.t_actual) - 3.0 * r.collision_time_s
    assert r.objective == pytest.approx(expected, abs=1e-9)
    # the same run without the collision charge scores better by exactly gamma * t_collision
    free = Scenario.model_validate({**s.model_dump(), "objective": {**WEIGHTS, "gamma": 0.0}})
    r0 = Simulator(free).run_episode(fixed(0), np.random.default_rng(0))
    assert r0.objective - r.objective == pytest.approx(3.0 * r.collision_time_s, abs=1e-9)


def test_recovery_gives_up_when_boxed_in(open_world) -> None:
    # Four boxes around the start leave no way out: recovery hands back after MAX_RECOVERY_S every time.
    cage = [
        {"shape": "square", "x": 2.5 + dx, "y": 2.5 + dy, "side_m": 0.3}
        for dx, dy in ((0.36, 0), (-0.36, 0), (0, 0.36), (0, -0.36))
    ]
    s = open_world((2.5, 2.5, 10.0), (4.5, 4.5), obstacles=cage)
    r = Simulator(s).run_episode(GoalSeekingPolicy(), np.random.default_rng(0), record=True)
    rec = r.trajectory.recovering.astype(int)
    edges = np.flatnonzero(np.diff(np.r_[0, rec, 0]))
    runs = edges[1::2] - edges[::2]
    assert r.steps == 600 and not r.reached
    assert runs.max() == int(math.ceil(5.0 / s.dt))
    assert len(runs) > 5
    assert (~r.trajectory.recovering).sum() > 0
