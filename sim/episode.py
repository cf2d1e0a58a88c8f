"""One episode, step by step: sensing -> 360-path state -> policy -> path selection -> motion.

`Simulator` holds one world (its own pymunk space, sonar model and buffers), so two simulators in a process
never affect each other. All randomness of an episode (its start, its noise) comes from the generator passed
to `reset`; the same scenario, policy and seed give a bit-identical trajectory.

Two engines drive the same episode. This module's `reset`/`step` loop is the reference: readable Python over
numba kernels, and what the Gymnasium env steps. `run_episode` hands the whole episode to the native engine
(sim/native: the same loop in C, every operation transcribed, the same numbers to the bit) whenever the
policy has a native form (`PathQualityPolicy.native`), and runs the reference loop otherwise.

The episode ends when the robot's true position is within the goal radius of the destination, or at t_epi.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal, NamedTuple

import numpy as np

from sim import native
from sim.drive import Drive, speed_from_quality
from sim.geometry import obstacle_arrays
from sim.noise import SQRT3
from sim.objective import ObjectiveTerms, episode_objective
from sim.odometry import Odometry
from sim.physics import World
from sim.platform import Platform
from sim.policy import N_PATHS, PathQualityPolicy, PathState
from sim.recovery import CollisionRecovery
from sim.scenario import Scenario
from sim.starts import Start, StartSampler
from sim.trajectory import Trajectory, TrajectoryRecorder

Engine = Literal["native", "reference"]

# The body is counted as touching when pymunk reports contact; asking it is only worth it this close.
CONTACT_CHECK_M = 0.01


@dataclass(frozen=True, slots=True)
class EpisodeResult:
    reached: bool
    steps: int
    time_s: float
    path_length_m: float
    collision_time_s: float
    recovery_time_s: float
    contact_time_s: float
    remaining_m: float
    noise_level: float
    start: Start
    end: tuple[float, float, float]
    terms: ObjectiveTerms
    trajectory: Trajectory | None = field(default=None, compare=False)

    @property
    def objective(self) -> float:
        return self.terms.objective

    def summary(self) -> dict:
        """The JSON-friendly result (no trajectory)."""
        t = self.terms
        return {
            "reached": self.reached,
            "steps": self.steps,
            "time_s": round(self.time_s, 6),
            "path_length_m": self.path_length_m,
            "collision_time_s": round(self.collision_time_s, 6),
            "recovery_time_s": round(self.recovery_time_s, 6),
            "contact_time_s": round(self.contact_time_s, 6),
            "remaining_m": self.remaining_m,
            "objective": t.objective,
            "d_best_m": t.d_best,
            "d_actual_m": t.d_actual,
            "t_best_s": t.t_best,
            "t_actual_s": t.t_actual,
            "noise_level": self.noise_level,
            "start": self.start.as_dict(),
            "end": {
                "x": self.end[0],
                "y": self.end[1],
                "heading_deg": (math.degrees(self.end[2]) + 180.0) % 360.0 - 180.0,
            },
        }


class Simulator:
    """One world and its robot. `engine`: "native" (the default when the extension is built) or "reference";
    `sonar="reference"` (pymunk's ray fan, for tests) implies the reference engine."""

    contact_check_m = CONTACT_CHECK_M

    def __init__(
        self,
        scenario: Scenario,
        platform: Platform | None = None,
        sonar: Literal["fast", "reference"] = "fast",
        engine: Engine | None = None,
    ) -> None:
        if engine is None:
            engine = "native" if native.available() and sonar == "fast" else "reference"
        if engine not in ("native", "reference"):
            raise ValueError(f"unknown engine {engine!r}; allowed: native, reference")
        if engine == "native" and sonar != "fast":
            raise ValueError("the native engine has the exact sonar only; sonar='reference' needs engine='reference'")
        self.scenario = scenario
        self.platform = platform or scenario.robot()
        self.dt = scenario.dt
        self.max_steps = scenario.steps
        self.destination = (scenario.destination.x, scenario.destination.y)
        self.goal_radius = scenario.goal_radius_m
        self.obstacles = obstacle_arrays(scenario)
        self.world = World(scenario, self.platform)
        self.drive = Drive(self.platform, self.dt)
        self.recovery = CollisionRecovery(self.platform, self.dt)
        self.engine = engine
        self._max_speed = self.platform.max_speed_mps
        speed_map = scenario.speed_map or self.platform.speed_map
        self._full_quality = speed_map.full_speed_quality
        self._map_speed = self._max_speed * speed_map.top_speed_fraction  # F's full speed
        gains = scenario.noise  # each signal's noise as a multiple of the level (sim/noise.py)
        self._sonar_gain, self._actuator_gain, self._odometry_gain = gains.sonar, gains.actuators, gains.odometry
        self._odometry_accumulates = gains.odometry_accumulates
        self._relative = gains.relative
        self._uniform = gains.distribution == "uniform"
        step_m, step_rad = self._max_speed * self.dt, self.drive.max_turn * self.dt  # a step at full speed, turn
        self.odometry = Odometry(None if self._relative else (step_m, step_m, step_rad))
        self._native = native.NativeEngine(self) if engine == "native" else None
        self._sonar_kind = sonar
        self._reference: _ReferenceParts | None = None
        clearance = self._native.clearance if self._native is not None else None
        self.starts = StartSampler(scenario, self.obstacles, self.world.reach, clearance)
        self._n_sonar = len(self.platform.sonar.sonars)
        self._range = self.platform.sonar.range_m
        self._reach = self.world.reach
        self._true = np.zeros(self._n_sonar)
        self._measured = np.zeros(self._n_sonar)
        self._factor = np.zeros(self._n_sonar)
        self._rng: np.random.Generator | None = None

    def _reference_parts(self) -> _ReferenceParts:
        """The reference loop's numba parts, built on first use: a process that only runs native episodes
        never imports numba (worker start-up)."""
        if self._reference is None:
            from sim.sonar import ClearanceQuery, make_sonar
            from sim.state import PathStateBuilder

            self._reference = _ReferenceParts(
                make_sonar(self._sonar_kind, self.platform.sonar, self.obstacles),
                PathStateBuilder(self.platform),
                ClearanceQuery(self.obstacles).nearest,
            )
            self.sonar, self.states, self._nearest = self._reference
        return self._reference

    # -- stepping interface (used by run_episode and the Gymnasium env) ------------------------------------

    def reset(self, rng: np.random.Generator, noise_level: float = 0.0, start: Start | None = None) -> PathState:
        """Start an episode; returns the first state. `start` None: drawn from the scenario's starts."""
        self._reference_parts()
        self._rng = rng
        self.noise = float(noise_level)
        self.start = start if start is not None else self.starts.sample(rng)
        h = math.radians(self.start.heading_deg)
        self.world.place(self.start.x, self.start.y, h)
        self.odometry.reset(self.start.x, self.start.y, h)
        self.drive.reset()
        self.recovery.reset()
        self.pose = (self.start.x, self.start.y, h)
        self.t_steps = 0
        self.path_length = 0.0
        self.recovery_steps = 0
        self.contact_steps = 0
        self.collision_steps = 0
        self.reached = False
        self.done = False
        self._contact: float | None = None
        # A lower bound on the free space around the body at self.pose (negative: it overlaps something).
        self._free = self._nearest(float(self.start.x), float(self.start.y))[0] - self._reach
        self.recorder: TrajectoryRecorder | None = None
        return self._observe()

    def record(self) -> None:
        """Record this episode's trajectory (call right after reset)."""
        self.recorder = TrajectoryRecorder(self.pose, self.odometry.pose())

    def _observe(self) -> PathState:
        x, y, h = self.pose
        m = self._measured
        if self.noise > 0.0:
            self.sonar.read(x, y, h, self._true)
            # m = true * (1 + noise * N(0, 1)) (or true + noise * range * N(0, 1)), in place: the draws land in
            # a buffer (the same stream as standard_normal(n)), so nothing is allocated per step.
            factor = self._unit_draws(self._factor)
            if self._relative:
                factor *= self.noise * self._sonar_gain
                factor += 1.0
                np.multiply(self._true, factor, out=m)
            else:
                factor *= self.noise * self._sonar_gain * self._range
                np.add(self._true, factor, out=m)
            np.clip(m, 0.0, self._range, out=m)
        else:  # without noise the measurement is the true reading: read it in place
            self.sonar.read(x, y, h, m)
        return self.states.update(m, self.odometry.pose(), self.destination)

    def _unit_draws(self, out: np.ndarray) -> np.ndarray:
        """Fill `out` with draws of mean 0 and standard deviation 1 from the episode's generator."""
        if not self._uniform:
            return self._rng.standard_normal(out=out)
        self._rng.random(out=out)  # [0, 1) -> [-sqrt(3), sqrt(3))
        out *= 2.0
        out -= 1.0
        out *= SQRT3
        return out

    def step(self, path: int, quality: float, qualities: np.ndarray | None = None) -> PathState:
        """Drive along `path` (index of the chosen path, degrees CCW from the nose) for one control step."""
        path_rad = math.radians((path + 180) % 360 - 180)
        speed = speed_from_quality(quality, self._map_speed, self._full_quality)
        target, omega = self.drive.plan(path_rad, speed)
        turn = self.recovery.override(self._measured, target, self.drive.v, self._contact)
        recovering = turn is not None
        if recovering:
            target, omega = 0.0, turn
        v = self.drive.limit(target)
        omega = self.drive.turn_within_wheels(omega, v)
        odo_noise = None
        if self.noise > 0.0:
            # Python floats, not numpy scalars: the same values, cheaper arithmetic downstream.
            e = (self.noise * self._unit_draws(np.empty(5))).tolist()
            a, g = self._actuator_gain, self._odometry_gain
            if self._relative:
                v *= 1.0 + e[0] * a
                omega *= 1.0 + e[1] * a
            else:
                v += e[0] * a * self._max_speed
                omega += e[1] * a * self.drive.max_turn
            odo_noise = (e[2] * g, e[3] * g, e[4] * g)

        before = self.pose
        after = self.world.advance(v, omega, self.dt, self._free)
        self.pose = after
        self.path_length += math.hypot(after[0] - before[0], after[1] - before[1])
        if self._odometry_accumulates:
            self.odometry.update(before, after, odo_noise)
        else:
            self.odometry.read(after, self.destination, odo_noise)

        # The clearance here decides whether to ask pymunk about contact now, and how finely to step
        # from here next time: one query serves both.
        reach = self._reach
        clearance, nearest, second = self._nearest(after[0], after[1])
        self._free = clearance - reach
        bearing = None
        if clearance - reach < CONTACT_CHECK_M:
            # When nothing else is within touching range, the nearest part is the only one pymunk need check.
            only = nearest if second - reach >= CONTACT_CHECK_M else None
            bearing = self.world.contact_bearing(after, only)
        self._contact = bearing
        contact = bearing is not None
        self.t_steps += 1
        self.recovery_steps += recovering
        self.contact_steps += contact
        self.collision_steps += recovering or contact

        gx, gy = self.destination
        self.reached = math.hypot(after[0] - gx, after[1] - gy) <= self.goal_radius
        self.done = self.reached or self.t_steps >= self.max_steps
        state = self._observe()
        if self.recorder is not None:
            self.recorder.add(after, self.odometry.pose(), self._measured, qualities, path, speed, recovering, contact)
        return state

    def result(self, trajectory: Trajectory | None = None) -> EpisodeResult:
        """The finished episode's result (`trajectory`: one recorded outside the reference loop)."""
        dt = self.dt
        terms = episode_objective(
            self.scenario.objective,
            start=(self.start.x, self.start.y),
            end=self.pose[:2],
            destination=self.destination,
            goal_radius_m=self.goal_radius,
            reached=self.reached,
            path_length_m=self.path_length,
            time_s=self.t_steps * dt,
            collision_time_s=self.collision_steps * dt,
            max_speed_mps=self.platform.max_speed_mps,
        )
        return EpisodeResult(
            reached=self.reached,
            steps=self.t_steps,
            time_s=self.t_steps * dt,
            path_length_m=self.path_length,
            collision_time_s=self.collision_steps * dt,
            recovery_time_s=self.recovery_steps * dt,
            contact_time_s=self.contact_steps * dt,
            remaining_m=terms.remaining_m,
            noise_level=self.noise,
            start=self.start,
            end=self.pose,
            terms=terms,
            trajectory=self.recorder.finish(dt) if self.recorder is not None else trajectory,
        )

    # -- a whole episode -----------------------------------------------------------------------------------

    def run_episode(
        self,
        policy: PathQualityPolicy,
        rng: np.random.Generator,
        *,
        noise_level: float = 0.0,
        start: Start | None = None,
        record: bool = False,
    ) -> EpisodeResult:
        spec = policy.native() if self._native is not None else None
        if spec is not None:
            return self._run_native(spec, policy, rng, noise_level, start, record)
        state = self.reset(rng, noise_level, start)
        if record:
            self.record()
        policy.begin_episode()
        step = self.step
        choose = policy.choose_path
        qualities = np.zeros(N_PATHS) if record else None
        while not self.done:
            path, quality = choose(state, qualities)
            state = step(path, quality, qualities)
        return self.result()

    def _run_native(
        self,
        spec: native.NativeSpec,
        policy: PathQualityPolicy,
        rng: np.random.Generator,
        noise_level: float,
        start: Start | None,
        record: bool,
    ) -> EpisodeResult:
        """run_episode on the native engine: reset's start and placement here, the loop in C, result() here."""
        self._rng = rng
        self.noise = float(noise_level)
        self.start = start if start is not None else self.starts.sample(rng)
        h = math.radians(self.start.heading_deg)
        self.world.place(self.start.x, self.start.y, h)
        self.recorder = None
        policy.begin_episode()
        out = self._native.run(spec, rng, self.noise, self.start, h, record)
        self.pose = out.end
        self.odometry.reset(*out.estimate)
        self.drive.v = out.drive_speed
        self.t_steps = out.steps
        self.path_length = out.path_length
        self.recovery_steps = out.recovery_steps
        self.contact_steps = out.contact_steps
        self.collision_steps = out.collision_steps
        self.reached = out.reached
        self.done = True
        return self.result(out.trajectory)


class _ReferenceParts(NamedTuple):
    sonar: Any
    states: Any
    nearest: Callable[[float, float], tuple[float, int, float]]
