"""Whole-episode throughput: the native engine against the reference engine, in one run, on one core.

Each control step is the whole loop of the paper: sensing -> 360-path state -> policy -> path selection ->
motion (pymunk). Episodes are made full length (600 control steps) by shrinking the goal radius to a
micrometre: the world and everything the policy sees are those of the preset, but no episode can end early,
and the script checks that every episode ran all its steps.

Configurations (the issue's table): `dense` with a network policy (a small population of random 2-10-1
networks taking turns: a step's cost depends on what the robot does, pressed against an obstacle pymunk works
harder, and random networks differ a lot in that), the rule-based navigator, the policy gradient's stochastic
policy, the Pioneer 3-DX (16 sonars) with a network, `dense-noise` (5% noise) with a network, and the random
driver (the paper's baseline, which never arrives: most of a paper-scale experiment's steps).

The engines alternate repetition by repetition (native, reference, native, ...) so that a change in the
machine's speed hits both; the ratio is the median of the per-pair ratios of CPU time. With `--plain`, the
native engine with its shortcuts off (`sim.native.testing.without_shortcuts`: every path evaluated and every draw
made as the reference does) is timed too, in the same rotation, and the shortcuts' speed-up printed. All of
them drive the same episodes and give the same numbers (tests/test_native_engine.py,
tests/test_native_shortcuts.py); this only times them.

Run by hand (prints, asserts nothing; timings depend on the machine):

    .venv/bin/python benchmarks/episode_throughput.py [--episodes N] [--repeats R] [--only NAME,...] [--plain]
"""

from __future__ import annotations

import os

# One core: keep numpy's BLAS and numba from starting thread pools (must precede importing numpy).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import resource  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from dataclasses import dataclass  # noqa: E402

import numpy as np  # noqa: E402

from learners.algorithms.mlp import MLPArchitecture, MLPPolicy, init_params  # noqa: E402
from learners.algorithms.policy_gradient import StochasticPathPolicy  # noqa: E402
from learners.algorithms.random_driver import RandomPolicy  # noqa: E402
from learners.algorithms.rule_based import RuleBasedPolicy  # noqa: E402
from sim import native  # noqa: E402
from sim.episode import Simulator  # noqa: E402
from sim.native import testing  # noqa: E402
from sim.policy import PathQualityPolicy  # noqa: E402
from sim.presets import load_preset  # noqa: E402

PARAMS_SEED = 0  # the generator of the networks' random parameters
N_NETWORKS = 10
GOAL_RADIUS_M = 1e-6  # unreachable in practice: every episode runs to t_epi
TARGET_EPISODES_PER_S = 500.0  # the network on `dense`
TARGET_RATIO = {"network": 5.0}  # the others: 4x
ARCH = MLPArchitecture()


@dataclass(frozen=True)
class Config:
    name: str
    preset: str
    platform: str | None
    noise: float
    policies: Callable[[], list[PathQualityPolicy]]


def networks() -> list[PathQualityPolicy]:
    rng = np.random.default_rng(PARAMS_SEED)
    return [MLPPolicy(ARCH, init_params(ARCH, rng)) for _ in range(N_NETWORKS)]


def stochastic() -> list[PathQualityPolicy]:
    rng = np.random.default_rng(PARAMS_SEED)
    draws = np.random.default_rng(PARAMS_SEED + 1)
    return [StochasticPathPolicy(ARCH, init_params(ARCH, rng), 0.05, 0.995, draws) for _ in range(N_NETWORKS)]


CONFIGS = [
    Config("network", "dense", None, 0.0, networks),
    Config("rule-based", "dense", None, 0.0, lambda: [RuleBasedPolicy()]),
    Config("policy-gradient", "dense", None, 0.0, stochastic),
    Config("pioneer-3dx", "dense", "pioneer-3dx", 0.0, networks),
    Config("dense-noise", "dense-noise", None, 0.05, networks),
    Config("random", "dense", None, 0.0, lambda: [RandomPolicy(np.random.default_rng(PARAMS_SEED + 2))]),
]


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kilobytes on Linux


def simulator(config: Config, engine: str) -> Simulator:
    """`engine`: native, reference, or plain (the native engine without its shortcuts)."""
    overrides: dict = {"goal_radius_m": GOAL_RADIUS_M}
    if config.platform:
        overrides["platform"] = config.platform
    sim = Simulator(load_preset(config.preset, overrides), engine="native" if engine == "plain" else engine)
    if engine == "plain":
        testing.without_shortcuts(sim.native_engine)
    return sim


def run_batch(sim: Simulator, policies: list[PathQualityPolicy], episodes: int, noise: float) -> tuple[float, int]:
    """Episode k: start seed k, policy k mod len(policies); CPU seconds and control steps."""
    steps = 0
    t0 = time.process_time()
    for seed in range(episodes):
        r = sim.run_episode(policies[seed % len(policies)], np.random.default_rng(seed), noise_level=noise)
        if r.steps != sim.max_steps:
            raise RuntimeError(f"expected a full-length episode of {sim.max_steps} steps, got {r.steps}")
        steps += r.steps
    return time.process_time() - t0, steps


def measure(config: Config, episodes: int, reference_episodes: int, repeats: int, plain: bool) -> dict:
    engines = ("native", "plain", "reference") if plain else ("native", "reference")
    sims = {engine: simulator(config, engine) for engine in engines}
    counts = {"native": episodes, "plain": episodes, "reference": reference_episodes}
    for sim in sims.values():  # warm up: numba compile or cache load
        run_batch(sim, config.policies(), 1, config.noise)
    per_step: dict[str, list[float]] = {engine: [] for engine in engines}
    for _ in range(repeats):
        for engine, sim in sims.items():
            seconds, steps = run_batch(sim, config.policies(), counts[engine], config.noise)
            per_step[engine].append(seconds / steps)

    def ratios(slow: str) -> list[float]:
        return [s / n for n, s in zip(per_step["native"], per_step[slow], strict=True)]

    out = {
        "us_per_step": {e: statistics.median(v) * 1e6 for e, v in per_step.items()},
        "episodes_per_s": {e: 1.0 / (statistics.median(v) * sims[e].max_steps) for e, v in per_step.items()},
        "ratio": statistics.median(ratios("reference")),
        "ratio_range": (min(ratios("reference")), max(ratios("reference"))),
    }
    if plain:
        out["plain_ratio"] = statistics.median(ratios("plain"))
        out["plain_range"] = (min(ratios("plain")), max(ratios("plain")))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=200, help="native episodes per repetition")
    ap.add_argument("--reference-episodes", type=int, default=40, help="reference episodes per repetition")
    ap.add_argument("--repeats", type=int, default=5, help="repetitions (medians reported)")
    ap.add_argument("--only", default="", help=f"comma-separated configurations of {[c.name for c in CONFIGS]}")
    ap.add_argument("--cpu", type=int, default=None, help="pin the process to this CPU (default: the first allowed)")
    ap.add_argument("--plain", action="store_true", help="also time the native engine with its shortcuts off")
    args = ap.parse_args()

    cpu = args.cpu if args.cpu is not None else min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpu})
    wanted = set(filter(None, args.only.split(",")))
    print(f"full-length episodes ({600} steps), pinned to CPU {cpu}, load {os.getloadavg()[0]:.1f}, "
          f"native build {native.build_name()} (EVONAV_NATIVE_BUILD picks one)")  # fmt: skip
    print(f"peak RSS after imports {peak_rss_mb():.1f} MB")
    print(
        f"{'configuration':<16} {'native eps/s':>12} {'us/step':>8} {'reference eps/s':>16} {'us/step':>8} "
        f"{'ratio':>6}  (min-max)   target"
    )
    for config in CONFIGS:
        if wanted and config.name not in wanted:
            continue
        m = measure(config, args.episodes, args.reference_episodes, args.repeats, args.plain)
        target = TARGET_RATIO.get(config.name, 4.0)
        verdict = "meets" if m["ratio"] >= target else "misses"
        lo, hi = m["ratio_range"]
        print(
            f"{config.name:<16} {m['episodes_per_s']['native']:>12.1f} {m['us_per_step']['native']:>8.2f} "
            f"{m['episodes_per_s']['reference']:>16.1f} {m['us_per_step']['reference']:>8.2f} "
            f"{m['ratio']:>6.2f}  ({lo:.2f}-{hi:.2f})   >= {target:.0f}x: {verdict}"
        )
        if config.name == "network":
            ok = "meets" if m["episodes_per_s"]["native"] >= TARGET_EPISODES_PER_S else "misses"
            print(f"{'':<16} target >= {TARGET_EPISODES_PER_S:.0f} episodes/s on one core: {ok}")
        if args.plain:
            lo, hi = m["plain_range"]
            print(
                f"{'':<16} shortcuts off: {m['episodes_per_s']['plain']:.1f} eps/s, "
                f"{m['us_per_step']['plain']:.2f} us/step; shortcuts' speed-up {m['plain_ratio']:.2f}x "
                f"({lo:.2f}-{hi:.2f})"
            )
    print(f"peak RSS (ru_maxrss) {peak_rss_mb():.1f} MB, load {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
