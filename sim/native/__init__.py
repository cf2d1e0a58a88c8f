"""The native episode engine: sim.episode's control loop in C, giving the reference engine's numbers exactly.

The reference engine steps an episode in Python, calling numba, numpy and pymunk a dozen times a control
step; most of its time is the crossing, not the work. This engine runs the whole episode in one call of a C
extension (sim/native/*.c, built by setup.py). Every part is a line-by-line transcription of the Python or
numba code it replaces, and where the reference calls compiled code (Chipmunk through pymunk, numpy's ufunc
loops, numpy's random distributions, CPython's math.hypot) this calls the very same functions through
pointers. Same scenario, policy and seed: the same trajectory, bit for bit (tests/test_native_engine.py
holds it to that across presets, platforms, noise levels and policies).

It is built from a simulator's engine contract (sim/engine_contract.py), which C reads by field name, and its
sim.physics.World, whose Chipmunk objects it steps (reached through sim/chipmunk.py). An episode's outcome is its
EpisodeResult. The parts one by one, for the tests, are sim.native.testing's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from sim import chipmunk
from sim.engine_contract import EngineContract
from sim.episode_result import EpisodeResult, episode_result
from sim.native.build import load as load_build
from sim.native.policies import NativeSpec
from sim.physics import World
from sim.starts import Start
from sim.trajectory import Trajectory

try:
    _engine = load_build()  # the module of the build this CPU runs (sim/native/build.py)
except ImportError as e:  # built without the extension (EVONAV_NO_NATIVE=1, or no C compiler)
    _engine = None
    _IMPORT_ERROR = str(e)
else:
    _IMPORT_ERROR = ""

PCG64_PROBE_SEED = 20261219


def available() -> bool:
    """Whether the extension was built (`pip install` builds it; it needs a C compiler)."""
    return _engine is not None


def unavailable_reason() -> str:
    return _IMPORT_ERROR or "the native engine is available"


def build_name() -> str | None:
    """Which build runs here, "avx2" or "baseline" (sim/native/build.py); None when the engine was not built."""
    return None if _engine is None else _engine.BUILD


def loaded() -> ModuleType | None:
    """The loaded build's module, for sim.native.testing; None when the engine was not built."""
    return _engine


@dataclass(frozen=True, slots=True)
class Links:
    """What the engine calls and steps besides the contract's numbers: one world's Chipmunk objects, Chipmunk's
    functions and cpContactPointSet's layout (sim/chipmunk.py), numpy's ufuncs, math.hypot and a PCG64 probe."""

    space: int
    parts: tuple[int, ...]  # sim.physics.World.parts' shapes, in its order
    chipmunk: dict[str, int]
    contact_point_set: dict[str, int]
    exp: Any
    cos: Any
    power: Any
    hypot: Any
    pcg64: Any  # a seeded PCG64's capsule, on which the engine checks its inline draws (pcg64.c)


class NativeEngine:
    """One simulator's world for the native engine, built once; `run` drives an episode."""

    def __init__(self, contract: EngineContract, world: World) -> None:
        if _engine is None:
            raise RuntimeError(f"the native engine was not built ({_IMPORT_ERROR}); use engine='reference'")
        self.contract = contract
        self.world = world
        probe = np.random.PCG64(PCG64_PROBE_SEED)  # alive while the engine checks its inline draws on it
        links = Links(
            space=chipmunk.address(chipmunk.handle(world.space)),
            parts=tuple(chipmunk.address(chipmunk.handle(part)) for part in world.parts),
            chipmunk=chipmunk.addresses(),
            contact_point_set=chipmunk.contact_point_set_layout(),
            exp=np.exp,
            cos=np.cos,
            power=np.power,
            hypot=math.hypot,
            pcg64=probe.capsule,
        )
        self.core = _engine.Engine(contract, links)  # the C engine; sim.native.testing reaches its parts

    def clearance(self, x: float, y: float) -> float:
        """sim.sonar.nearest_clearance of this world."""
        return self.core.clearance(x, y)

    def run(
        self, spec: NativeSpec, rng: np.random.Generator, noise_level: float, start: Start, record: bool
    ) -> EpisodeResult:
        """Drive one episode from `start` (the body already placed there by World.place) with `spec`'s policy;
        noise draws from `rng`, as the reference loop draws them."""
        world = self.world
        buffers = self._buffers() if record else None
        out = self.core.run(
            spec,
            rng.bit_generator.capsule,
            noise_level,
            float(start.x),
            float(start.y),
            math.radians(start.heading_deg),
            chipmunk.address(chipmunk.handle(world.body)),
            chipmunk.address(chipmunk.handle(world.shape)),
            buffers,
        )
        return episode_result(
            self.contract,
            start=start,
            noise_level=noise_level,
            end=(out.x, out.y, out.heading),
            reached=out.reached,
            steps=out.steps,
            path_length_m=out.path_length,
            recovery_steps=out.recovery_steps,
            contact_steps=out.contact_steps,
            collision_steps=out.collision_steps,
            trajectory=None if buffers is None else self._trajectory(buffers, out.steps),
        )

    def _trajectory(self, buffers: tuple[np.ndarray, ...], steps: int) -> Trajectory:
        poses, estimates, sonar, quality, path, speed, recovering, contact = buffers
        return Trajectory(
            dt=self.contract.drive.dt,
            true_pose=poses[: steps + 1].copy(),
            estimated_pose=estimates[: steps + 1].copy(),
            sonar=sonar[:steps].copy(),
            quality=quality[:steps].copy(),
            path=path[:steps].copy(),
            speed=speed[:steps].copy(),
            recovering=recovering[:steps].copy(),
            contact=contact[:steps].copy(),
        )

    def _buffers(self) -> tuple[np.ndarray, ...]:
        t = self.contract.task.max_steps
        n_sonars = self.contract.geometry.ring.shape[1]
        return (
            np.empty((t + 1, 3)),
            np.empty((t + 1, 3)),
            np.empty((t, n_sonars)),
            np.empty((t, 360), dtype=np.float32),
            np.empty(t, dtype=np.int16),
            np.empty(t),
            np.empty(t, dtype=bool),
            np.empty(t, dtype=bool),
        )
