"""Sonar ring speed: the exact numba kernel against the pymunk reference, in a `dense`-like world.

Run by hand: .venv/bin/python benchmarks/sonar_speed.py
Prints microseconds per ring reading for each implementation and their ratio; asserts nothing.
"""

from __future__ import annotations

import math
import time

import numpy as np

from sim.platform import COMPACT, PIONEER_3DX, Platform
from sim.sonar import FastSonar, ObstacleArrays, PymunkSonar, nearest_clearance

SEED = 20240611
ARENA_M = 5.0
N_CIRCLES = 15


def dense_world(rng: np.random.Generator) -> ObstacleArrays:
    """15 circles of radius 0.15-0.3 m anywhere in the 5 x 5 m arena, like the `dense` preset."""
    circles = np.column_stack(
        [
            rng.uniform(0, ARENA_M, N_CIRCLES),
            rng.uniform(0, ARENA_M, N_CIRCLES),
            rng.uniform(0.15, 0.3, N_CIRCLES),
        ]
    )
    return ObstacleArrays(circles, np.zeros((0, 4)), ARENA_M, ARENA_M)


def free_poses(world: ObstacleArrays, body_m: float, n: int, rng: np.random.Generator) -> list:
    """Poses (Python floats, as the simulator passes them) where the robot's body is clear."""
    poses = []
    while len(poses) < n:
        x, y = rng.uniform(0, ARENA_M, 2)
        if nearest_clearance(world, x, y) > body_m:
            poses.append((float(x), float(y), float(rng.uniform(-math.pi, math.pi))))
    return poses


def us_per_read(sonar, poses: list, repeats: int) -> float:
    """Best of `repeats` passes over the poses (on a shared machine the minimum is the signal)."""
    out = np.zeros(sonar.n_sonars)
    sonar.read(*poses[0], out)  # compile or load the kernel before timing
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for x, y, heading in poses:
            sonar.read(x, y, heading, out)
        best = min(best, (time.perf_counter() - start) / len(poses))
    return best * 1e6


def max_disagreement(a, b, poses: list) -> float:
    out_a, out_b = np.zeros(a.n_sonars), np.zeros(b.n_sonars)
    worst = 0.0
    for pose in poses:
        a.read(*pose, out_a)
        b.read(*pose, out_b)
        worst = max(worst, float(np.abs(out_a - out_b).max()))
    return worst


def main() -> None:
    rng = np.random.default_rng(SEED)
    world = dense_world(rng)
    print(f"dense-like world: {N_CIRCLES} circles + 4 walls, {ARENA_M:g} x {ARENA_M:g} m, seed {SEED}")
    platform: Platform
    for platform in (COMPACT, PIONEER_3DX):
        ring = platform.sonar
        poses = free_poses(world, platform.radius_m, 20_000, rng)
        fast, reference = FastSonar(ring, world), PymunkSonar(ring, world)
        fast_us = us_per_read(fast, poses, repeats=5)
        reference_us = us_per_read(reference, poses[:200], repeats=2)
        worst = max_disagreement(fast, reference, poses[:200])
        print(
            f"{platform.name:>12}: {len(ring.sonars):2d} sonars, cone {ring.cone_deg:g} deg | "
            f"fast {fast_us:8.3f} us/read | reference {reference_us:9.1f} us/read | "
            f"ratio {reference_us / fast_us:7.0f}x | max |fast - reference| {worst:.1e} m"
        )


if __name__ == "__main__":
    main()
