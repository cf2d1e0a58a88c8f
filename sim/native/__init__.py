"""The native episode engine: sim.episode's control loop in C, giving the reference engine's numbers exactly.

The reference engine steps an episode in Python, calling numba, numpy and pymunk a dozen times a control
step; most of its time is the crossing, not the work. This engine runs the whole episode in one call of a C
extension (sim/native/*.c, built by setup.py). Every part is a line-by-line transcription of the Python or
numba code it replaces, and where the reference calls compiled code (Chipmunk through pymunk, numpy's ufunc
loops, numpy's random distributions, CPython's math.hypot) this calls the very same functions through
pointers. Same scenario, policy and seed: the same trajectory, bit for bit (tests/sim/test_native_engine.py
holds it to that across presets, platforms, noise levels and policies).

The world itself (the pymunk space, its static shapes, the episode's body) is still built and placed by
sim.physics.World, and the start drawn by sim.starts; this module hands their pointers to the engine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from sim import drive as _drive
from sim import physics as _physics
from sim.geometry import path_sonars, sonar_frame
from sim.native.build import load as load_build
from sim.native.policies import NativeSpec
from sim.policy import PathState
from sim.trajectory import Trajectory

if TYPE_CHECKING:
    from sim.episode import Simulator
    from sim.starts import Start

try:
    _engine = load_build()  # the module of the build this CPU runs (sim/native/build.py)
except ImportError as e:  # built without the extension (EVONAV_NO_NATIVE=1, or no C compiler)
    _engine = None
    _IMPORT_ERROR = str(e)
else:
    _IMPORT_ERROR = ""

_CHIPMUNK = (
    "cpSpaceStep",
    "cpBodyGetAngle",
    "cpBodySetVelocity",
    "cpBodySetAngularVelocity",
    "cpBodyGetPosition",
    "cpShapesCollide",
    "cpSpaceShapeQuery",
    "cpShapeGetCollisionType",
)


PCG64_PROBE_SEED = 20261219


def available() -> bool:
    """Whether the extension was built (`pip install` builds it; it needs a C compiler)."""
    return _engine is not None


def unavailable_reason() -> str:
    return _IMPORT_ERROR or "the native engine is available"


def compiled() -> ModuleType | None:
    """The loaded build's module (sim.native._engine or _engine_avx2), for its test hooks; None when not built."""
    return _engine


def build_name() -> str | None:
    """Which build runs here, "avx2" or "baseline" (sim/native/build.py); None when the engine was not built."""
    return None if _engine is None else _engine.BUILD


def _address(cdata) -> int:
    from pymunk._chipmunk import ffi

    return int(ffi.cast("uintptr_t", cdata))


@dataclass(frozen=True, slots=True)
class NativeOutcome:
    """What one native episode leaves: the Simulator turns it into an EpisodeResult."""

    steps: int
    recovery_steps: int
    contact_steps: int
    collision_steps: int
    path_length: float
    reached: bool
    end: tuple[float, float, float]
    estimate: tuple[float, float, float]
    drive_speed: float
    trajectory: Trajectory | None


class NativeEngine:
    """One Simulator's world for the native engine, built once; `run` drives an episode."""

    def __init__(self, sim: Simulator) -> None:
        if _engine is None:
            raise RuntimeError(f"the native engine was not built ({_IMPORT_ERROR}); use engine='reference'")
        from pymunk._chipmunk import ffi, lib

        d, rec, world = sim.drive, sim.recovery, sim.world
        robot = (
            d.dt,
            d.max_speed,
            d.max_turn,
            d.half_axle,
            d.accel_step,
            d.decel_step,
            _drive.TURN_TIME_S,
            _drive.FORWARD_CONE_RAD,
            sim._full_quality,
            sim._map_speed,
            rec.stop,
            rec.half_over_decel,
            rec.release,
            rec.turn,
            rec.max_steps,
            world.reach,
            world.turn_sweep,
            _physics.SUBSTEP_TRAVEL_M,
            _physics.MAX_SUBSTEPS,
            sim.contact_check_m,
            sim.destination[0],
            sim.destination[1],
            sim.goal_radius,
            sim.max_steps,
            sim._sonar_gain,
            sim._actuator_gain,
            sim._odometry_gain,
            int(sim._odometry_accumulates),
            int(sim._relative),
            int(sim._uniform),
        )
        ob = sim.obstacles
        self._sim = sim
        self._n_sonars = len(sim.platform.sonar.sonars)
        # False: none of the engine's shortcuts (the network's and the rule-based argmax by bounds, the random
        # driver's inline PCG64, the arrival test by the C library's hypot, the policy gradient's step laid out
        # by hidden units), every number computed as the reference computes it; for tests and benchmarks.
        self.shortcuts = True
        probe = np.random.PCG64(PCG64_PROBE_SEED)  # kept alive while the engine checks its inline draws on it
        self._engine = _engine.Engine(
            np.ascontiguousarray(ob.circles),
            np.ascontiguousarray(ob.squares),
            ob.width,
            ob.height,
            sonar_frame(sim.platform.sonar),
            float(sim.platform.sonar.range_m),
            path_sonars(sim.platform),
            robot,
            tuple(rec.front.tolist()),
            tuple(rec.left.tolist()),
            tuple(rec.right.tolist()),
            _address(world.space._space),
            tuple(_address(part._shape) for part in world.parts),
            tuple(_address(ffi.addressof(lib, name)) for name in _CHIPMUNK),
            np.exp,
            np.cos,
            np.power,
            math.hypot,
            probe.capsule,
        )

    # The parts of a step, each the number its reference computes (the tests pin them one by one).

    def clearance(self, x: float, y: float) -> float:
        """sim.sonar.nearest_clearance of this world."""
        return self._engine.clearance(x, y)

    def nearest(self, x: float, y: float) -> tuple[float, int, float]:
        """sim.sonar.ClearanceQuery.nearest of this world."""
        return self._engine.nearest(x, y)

    def sonar(self, x: float, y: float, heading: float) -> list[float]:
        """sim.sonar.FastSonar.read at this pose."""
        return self._engine.sonar(x, y, heading)

    def path_state(self, readings: np.ndarray, estimate: tuple[float, float, float], state: PathState) -> None:
        """sim.state.PathStateBuilder.update's distance and heading_diff, into `state`."""
        self._engine.path_state(
            np.ascontiguousarray(readings, dtype=np.float64), *estimate, state.distance, state.heading_diff
        )

    def choose(
        self, spec: NativeSpec, state: PathState, qualities: np.ndarray | None = None, plain: bool = False
    ) -> tuple[int, float]:
        """The policy's choose_path on any `state` (a network evaluates all 360 paths, as the reference does;
        the policy gradient's step is laid out by units, sim/native/policy_gradient.c, unless `plain`)."""
        return self._engine.choose(spec, state.distance, state.heading_diff, qualities, plain)

    def choose_at(
        self,
        spec: NativeSpec,
        readings: np.ndarray,
        estimate: tuple[float, float, float],
        qualities: np.ndarray | None = None,
        plain: bool = False,
    ) -> tuple[int, float]:
        """The policy's choose_path on the state of `readings` at the estimated pose, as an episode chooses: a
        network finds the argmax by bounds, the rule-based navigator from a few paths a sonar sector
        (sim/native/policies.c), unless `plain`."""
        readings = np.ascontiguousarray(readings, dtype=np.float64)
        return self._engine.choose_at(spec, readings, *estimate, qualities, plain)

    def run(
        self, spec: NativeSpec, rng: np.random.Generator, noise: float, start: Start, heading: float, record: bool
    ) -> NativeOutcome:
        """Drive one episode from `start` (the body already placed there by World.place) with `spec`'s policy;
        noise draws from `rng`, as the reference loop draws them."""
        world = self._sim.world
        buffers = self._buffers() if record else None
        out = self._engine.run(
            spec,
            rng.bit_generator.capsule,
            noise,
            float(start.x),
            float(start.y),
            heading,
            _address(world.body._body),
            _address(world.shape._shape),
            buffers,
            not self.shortcuts,
        )
        steps = out[0]
        trajectory = None
        if buffers is not None:
            poses, estimates, sonar, quality, path, speed, recovering, contact = buffers
            trajectory = Trajectory(
                dt=self._sim.dt,
                true_pose=poses[: steps + 1].copy(),
                estimated_pose=estimates[: steps + 1].copy(),
                sonar=sonar[:steps].copy(),
                quality=quality[:steps].copy(),
                path=path[:steps].copy(),
                speed=speed[:steps].copy(),
                recovering=recovering[:steps].copy(),
                contact=contact[:steps].copy(),
            )
        return NativeOutcome(
            steps=steps,
            recovery_steps=out[1],
            contact_steps=out[2],
            collision_steps=out[3],
            path_length=out[4],
            reached=out[5],
            end=(out[6], out[7], out[8]),
            estimate=(out[9], out[10], out[11]),
            drive_speed=out[12],
            trajectory=trajectory,
        )

    def _buffers(self) -> tuple[np.ndarray, ...]:
        t = self._sim.max_steps
        return (
            np.empty((t + 1, 3)),
            np.empty((t + 1, 3)),
            np.empty((t, self._n_sonars)),
            np.empty((t, 360), dtype=np.float32),
            np.empty(t, dtype=np.int16),
            np.empty(t),
            np.empty(t, dtype=bool),
            np.empty(t, dtype=bool),
        )
