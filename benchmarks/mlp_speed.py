"""How fast the path-quality network picks a path (figure 4, steps 3.1-3.2), per control step.

The simulator targets about 60 000 control steps a second, which leaves the network some 5-8 us to
evaluate 360 paths. Compares the float32 numba `MLPPolicy.choose_path` with the float64 numpy
reference (`path_quality` + argmax), and reports policy construction (done once per episode by the
evolver). Prints, never asserts: timings depend on the machine.

    .venv/bin/python benchmarks/mlp_speed.py
"""

from __future__ import annotations

import time

import numpy as np

from learners.algorithms.mlp import MLPArchitecture, MLPPolicy, init_params
from sim.policy import N_PATHS, PathQualityPolicy, PathState


def per_call_us(fn, states: list[PathState], calls: int, repeats: int = 5) -> float:
    """Best-of-`repeats` mean time of one call, cycling through `states`."""
    best = float("inf")
    n = len(states)
    for _ in range(repeats):
        t0 = time.perf_counter()
        for k in range(calls):
            fn(states[k % n])
        best = min(best, (time.perf_counter() - t0) / calls)
    return best * 1e6


def main() -> None:
    rng = np.random.default_rng(0)
    arch = MLPArchitecture()
    params = init_params(arch, rng) * 3
    policy = MLPPolicy(arch, params)
    states = [
        PathState(distance=rng.uniform(0.0, 5.0, N_PATHS), heading_diff=rng.uniform(-180, 180, N_PATHS))
        for _ in range(64)
    ]

    t0 = time.perf_counter()
    policy.choose_path(states[0])  # first call: compile, or load from numba's on-disk cache
    first_ms = (time.perf_counter() - t0) * 1e3

    fast = per_call_us(policy.choose_path, states, 50_000)
    reference = per_call_us(lambda s: PathQualityPolicy.choose_path(policy, s), states, 5_000)
    t0 = time.perf_counter()
    for _ in range(5_000):
        MLPPolicy(arch, params)
    build = (time.perf_counter() - t0) / 5_000 * 1e6

    print(f"network 2 -> {arch.hidden} -> 1, {N_PATHS} paths")
    print(f"  first call (compile or cache load): {first_ms:8.1f} ms")
    print(f"  choose_path, float32 numba:          {fast:8.2f} us/call")
    print(f"  reference, float64 numpy + argmax:   {reference:8.2f} us/call")
    print(f"  speed-up:                            {reference / fast:8.1f} x")
    print(f"  MLPPolicy construction:              {build:8.2f} us")
    print(f"  choose_path calls per second:        {1e6 / fast:8.0f}")


if __name__ == "__main__":
    main()
