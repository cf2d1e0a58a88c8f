"""The engine contract: everything fixed about one simulator's episodes, named, frozen, built once.

Both episode engines are built from it: the reference loop (sim/episode.py) reads its numbers, the native engine
(sim/native) hands it to C, which reads each field by its name here (sim/native/contract.c). So the two engines
take the robot, the world, the task and the noise model from one place and cannot disagree on a constant.

Pure: it builds from the scenario and the platform alone, with no physics and no compiled code, and every array
in it is read-only. The numbers are the ones the reference's parts compute for themselves (sim.drive.Drive,
sim.recovery.CollisionRecovery, sim.geometry), taken from those parts, not copied from their formulas.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.drive import FORWARD_CONE_RAD, TURN_TIME_S, Drive
from sim.geometry import ObstacleArrays, obstacle_arrays, path_sonars, sonar_frame
from sim.objective import ObjectiveWeights
from sim.platform import Platform
from sim.recovery import CollisionRecovery
from sim.scenario import Scenario

# Near obstacles a control step is split into substeps of at most this much travel (and at most this many), so
# the body cannot sink into an obstacle by more than a few millimetres before the solver pushes it out.
SUBSTEP_TRAVEL_M = 0.005
MAX_SUBSTEPS = 20
# The body is counted as touching when pymunk reports contact; asking it is only worth it this close.
CONTACT_CHECK_M = 0.01


@dataclass(frozen=True, slots=True)
class WorldGeometry:
    """The static world and the sonar ring, as the sonar and clearance queries take them."""

    obstacles: ObstacleArrays  # circles (n, 3), squares (n, 4), width, height
    ring: np.ndarray  # (6, n_sonars) float64: sim.geometry.sonar_frame
    range_m: float
    path_sonar: np.ndarray  # (360,) int64: for each path, the sonar nearest its angle (sim.geometry.path_sonars)


@dataclass(frozen=True, slots=True)
class DriveLimits:
    """sim.drive.Drive's constants and the speed map F."""

    dt: float
    max_speed: float
    max_turn: float
    half_axle: float
    accel_step: float
    decel_step: float
    turn_time_s: float
    forward_cone_rad: float
    full_speed_quality: float  # F is full from this path quality
    map_speed: float  # F's full speed: the platform's top speed x the map's top-speed fraction


@dataclass(frozen=True, slots=True)
class RecoveryRule:
    """sim.recovery.CollisionRecovery's constants: which sonars look ahead, left and right, and its distances."""

    front: tuple[int, ...]
    left: tuple[int, ...]
    right: tuple[int, ...]
    stop: float
    half_over_decel: float
    release: float
    turn: float
    max_steps: int


@dataclass(frozen=True, slots=True)
class BodyStepping:
    """How the body's motion is stepped (sim.physics.World.advance) and when contact is asked about."""

    reach: float  # how far the body reaches from its rotation centre
    turn_sweep: float  # how far a turn sweeps a point of its outline per radian
    substep_travel_m: float
    max_substeps: int
    contact_check_m: float


@dataclass(frozen=True, slots=True)
class Task:
    """Where the robot is to go, how long it has, and how the episode is scored."""

    destination: tuple[float, float]
    goal_radius: float
    max_steps: int
    objective: ObjectiveWeights


@dataclass(frozen=True, slots=True)
class NoiseModel:
    """Each signal's noise as a multiple of the episode's level, and its form (sim/noise.py)."""

    sonar_gain: float
    actuator_gain: float
    odometry_gain: float
    odometry_accumulates: bool  # dead reckoning (sim.odometry.Odometry.update), else read afresh each step
    relative: bool  # noise x the value, else x the signal's full scale
    uniform: bool  # uniform draws of unit variance, else Gaussian


@dataclass(frozen=True, slots=True)
class EngineContract:
    geometry: WorldGeometry
    drive: DriveLimits
    recovery: RecoveryRule
    stepping: BodyStepping
    task: Task
    noise: NoiseModel


def body_reach(platform: Platform) -> tuple[float, float]:
    """(reach, turn_sweep) of the platform's footprint: a circle turning about its centre sweeps nothing new."""
    if platform.footprint == "circle":
        return platform.radius_m, 0.0
    reach = max(math.hypot(x, y) for x, y in platform.box_corners())
    return reach, reach


def engine_contract(scenario: Scenario, platform: Platform) -> EngineContract:
    dt = scenario.dt
    drive = Drive(platform, dt)
    recovery = CollisionRecovery(platform, dt)
    speed_map = scenario.speed_map or platform.speed_map
    reach, turn_sweep = body_reach(platform)
    gains = scenario.noise
    return EngineContract(
        geometry=WorldGeometry(
            obstacles=obstacle_arrays(scenario),
            ring=_readonly(sonar_frame(platform.sonar)),
            range_m=float(platform.sonar.range_m),
            path_sonar=_readonly(path_sonars(platform)),
        ),
        drive=DriveLimits(
            dt=drive.dt,
            max_speed=drive.max_speed,
            max_turn=drive.max_turn,
            half_axle=drive.half_axle,
            accel_step=drive.accel_step,
            decel_step=drive.decel_step,
            turn_time_s=TURN_TIME_S,
            forward_cone_rad=FORWARD_CONE_RAD,
            full_speed_quality=speed_map.full_speed_quality,
            map_speed=platform.max_speed_mps * speed_map.top_speed_fraction,
        ),
        recovery=RecoveryRule(
            front=tuple(recovery.front.tolist()),
            left=tuple(recovery.left.tolist()),
            right=tuple(recovery.right.tolist()),
            stop=recovery.stop,
            half_over_decel=recovery.half_over_decel,
            release=recovery.release,
            turn=recovery.turn,
            max_steps=recovery.max_steps,
        ),
        stepping=BodyStepping(
            reach=reach,
            turn_sweep=turn_sweep,
            substep_travel_m=SUBSTEP_TRAVEL_M,
            max_substeps=MAX_SUBSTEPS,
            contact_check_m=CONTACT_CHECK_M,
        ),
        task=Task(
            destination=(scenario.destination.x, scenario.destination.y),
            goal_radius=scenario.goal_radius_m,
            max_steps=scenario.steps,
            objective=scenario.objective,
        ),
        noise=NoiseModel(
            sonar_gain=gains.sonar,
            actuator_gain=gains.actuators,
            odometry_gain=gains.odometry,
            odometry_accumulates=gains.odometry_accumulates,
            relative=gains.relative,
            uniform=gains.distribution == "uniform",
        ),
    )


def _readonly(array: np.ndarray) -> np.ndarray:
    array = np.ascontiguousarray(array)
    array.setflags(write=False)
    return array
