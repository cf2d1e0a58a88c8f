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
from typing import Any, Literal, NamedTuple

import numpy as np

from sim import native
from sim.drive import Drive, speed_from_quality
from sim.engine_contract import engine_contract
from sim.episode_result import EpisodeResult, episode_result
from sim.noise import SQRT3
from sim.odometry import Odometry
from sim.physics import World
from sim.platform import Platform
from sim.policy import N_PATHS, PathQualityPolicy, PathState
from sim.recovery import CollisionRecovery
from sim.scenario import Scenario
from sim.starts import Start, StartSampler
from sim.trajectory import TrajectoryRecorder

__all__ = ["Engine", "EpisodeResult", "Simulator"]

Engine = Literal["native", "reference"]


class Simulator:
    """One world and its robot. `engine`: "native" (the default when the extension is built) or "reference";
    `sonar="reference"` (pymunk's ray fan, for tests) implies the reference engine."""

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
        # What both engines are built from; the reference loop below reads its numbers from it too.
        self.contract = contract = engine_contract(scenario, self.platform)
        self.dt = scenario.dt
        self.max_steps = scenario.steps
        self.destination = contract.task.destination
        self.goal_radius = contract.task.goal_radius
        self.obstacles = contract.geometry.obstacles
        self.world = World(scenario, self.platform)
        self.drive = Drive(self.platform, self.dt)
        self.recovery = CollisionRecovery(self.platform, self.dt)
        self.engine = engine
        d = contract.drive
        step_m, step_rad = d.max_speed * d.dt, d.max_turn * d.dt  # a step at full speed, and at full turn
        self.odometry = Odometry(None if contract.noise.relative else (step_m, step_m, step_rad))
        # None on the reference engine; else the native engine of this simulator's world (its tests reach its
        # parts through sim.native.testing).
        self.native_engine = native.NativeEngine(contract, self.world) if engine == "native" else None
        self._sonar_kind = sonar
        self._reference: _ReferenceParts | None = None
        clearance = self.native_engine.clearance if self.native_engine is not None else None
        self.starts = StartSampler(scenario, self.obstacles, contract.stepping.reach, clearance)
        n_sonars = len(self.platform.sonar.sonars)
        self._true = np.zeros(n_sonars)
        self._measured = np.zeros(n_sonars)
        self._factor = np.zeros(n_sonars)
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
        self._free = self._nearest(float(self.start.x), float(self.start.y))[0] - self.contract.stepping.reach
        self.recorder: TrajectoryRecorder | None = None
        return self._observe()

    def record(self) -> None:
        """Record this episode's trajectory (call right after reset)."""
        self.recorder = TrajectoryRecorder(self.pose, self.odometry.pose())

    def _observe(self) -> PathState:
        x, y, h = self.pose
        m = self._measured
        if self.noise > 0.0:
            gain, range_m = self.contract.noise.sonar_gain, self.contract.geometry.range_m
            self.sonar.read(x, y, h, self._true)
            # m = true * (1 + noise * N(0, 1)) (or true + noise * range * N(0, 1)), in place: the draws land in
            # a buffer (the same stream as standard_normal(n)), so nothing is allocated per step.
            factor = self._unit_draws(self._factor)
            if self.contract.noise.relative:
                factor *= self.noise * gain
                factor += 1.0
                np.multiply(self._true, factor, out=m)
            else:
                factor *= self.noise * gain * range_m
                np.add(self._true, factor, out=m)
            np.clip(m, 0.0, range_m, out=m)
        else:  # without noise the measurement is the true reading: read it in place
            self.sonar.read(x, y, h, m)
        return self.states.update(m, self.odometry.pose(), self.destination)

    def _unit_draws(self, out: np.ndarray) -> np.ndarray:
        """Fill `out` with draws of mean 0 and standard deviation 1 from the episode's generator."""
        if not self.contract.noise.uniform:
            return self._rng.standard_normal(out=out)
        self._rng.random(out=out)  # [0, 1) -> [-sqrt(3), sqrt(3))
        out *= 2.0
        out -= 1.0
        out *= SQRT3
        return out

    def step(self, path: int, quality: float, qualities: np.ndarray | None = None) -> PathState:
        """Drive along `path` (index of the chosen path, degrees CCW from the nose) for one control step."""
        c = self.contract
        path_rad = math.radians((path + 180) % 360 - 180)
        speed = speed_from_quality(quality, c.drive.map_speed, c.drive.full_speed_quality)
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
            a, g = c.noise.actuator_gain, c.noise.odometry_gain
            if c.noise.relative:
                v *= 1.0 + e[0] * a
                omega *= 1.0 + e[1] * a
            else:
                v += e[0] * a * c.drive.max_speed
                omega += e[1] * a * self.drive.max_turn
            odo_noise = (e[2] * g, e[3] * g, e[4] * g)

        before = self.pose
        after = self.world.advance(v, omega, self.dt, self._free)
        self.pose = after
        self.path_length += math.hypot(after[0] - before[0], after[1] - before[1])
        if c.noise.odometry_accumulates:
            self.odometry.update(before, after, odo_noise)
        else:
            self.odometry.read(after, self.destination, odo_noise)

        # The clearance here decides whether to ask pymunk about contact now, and how finely to step
        # from here next time: one query serves both.
        reach = c.stepping.reach
        clearance, nearest, second = self._nearest(after[0], after[1])
        self._free = clearance - reach
        bearing = None
        touching = c.stepping.contact_check_m
        if clearance - reach < touching:
            # When nothing else is within touching range, the nearest part is the only one pymunk need check.
            only = nearest if second - reach >= touching else None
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

    def result(self) -> EpisodeResult:
        """The stepped episode's result (`run_episode` returns its own)."""
        return episode_result(
            self.contract,
            start=self.start,
            noise_level=self.noise,
            end=self.pose,
            reached=self.reached,
            steps=self.t_steps,
            path_length_m=self.path_length,
            recovery_steps=self.recovery_steps,
            contact_steps=self.contact_steps,
            collision_steps=self.collision_steps,
            trajectory=self.recorder.finish(self.dt) if self.recorder is not None else None,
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
        spec = policy.native() if self.native_engine is not None else None
        if spec is not None:
            # The start is drawn and the body placed here, as reset does; the loop and the result are C's.
            if start is None:
                start = self.starts.sample(rng)
            self.world.place(start.x, start.y, math.radians(start.heading_deg))
            policy.begin_episode()
            return self.native_engine.run(spec, rng, float(noise_level), start, record)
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


class _ReferenceParts(NamedTuple):
    sonar: Any
    states: Any
    nearest: Callable[[float, float], tuple[float, int, float]]
