"""Whole-episode throughput on `dense`: the fast sonar against the pymunk reference, in one run.

The issue's target: at least 100 full-length episodes (600 control steps) a second on one core, with a
policy that evaluates the 2-10-1 sigmoid network on all 360 paths every step. Each control step is the
whole loop of the paper: sensing -> 360-path state -> policy -> path selection -> motion (pymunk).

Episodes are made full length by shrinking the goal radius to a micrometre: the world, the destination
and so everything the policy sees are those of `dense`, but no episode can end early. The script checks
that every episode ran all its steps.

The policies are a small population of random networks (`init_params`, one generator with a fixed seed),
episode k driven by network k mod N, with start seeds 0, 1, 2, ...: how fast a step is depends on what the
robot does (pressed against an obstacle, pymunk is asked about contact every step), and random networks
differ a lot in that, so one network alone would make the number depend on the seed. The share of steps
spent in contact or recovery is printed with the timings.

Run by hand (prints, asserts nothing; timings depend on the machine):

    .venv/bin/python benchmarks/episode_throughput.py [--episodes N] [--sonar fast|reference|both]

--episodes is the fast sonar's count per repetition; the reference (some 4 ms a step) runs
--reference-episodes (default 2). Peak memory is the process's ru_maxrss.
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
from dataclasses import dataclass  # noqa: E402

import numpy as np  # noqa: E402

from learners.mlp import MLPArchitecture, MLPPolicy, init_params  # noqa: E402
from sim.episode import EpisodeResult, Simulator  # noqa: E402
from sim.presets import load_preset  # noqa: E402

PARAMS_SEED = 0  # the generator of the networks' random parameters
N_NETWORKS = 10
GOAL_RADIUS_M = 1e-6  # unreachable in practice: every episode runs to t_epi
TARGET_EPISODES_PER_S = 100.0


@dataclass(frozen=True)
class Timing:
    sonar: str
    episodes: int
    steps: int
    seconds: list[float]  # one per repetition
    contact_share: float  # of all steps, those in which the body touched something
    recovery_share: float  # ... and those in which collision recovery had control
    maxrss_mb: float  # process peak resident set after this sonar's runs

    @property
    def median_s(self) -> float:
        return statistics.median(self.seconds)

    @property
    def steps_per_s(self) -> float:
        return self.steps / self.median_s

    @property
    def episodes_per_s(self) -> float:
        return self.episodes / self.median_s


def peak_rss_mb() -> float:
    # ru_maxrss is in kilobytes on Linux.
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def run_batch(sim: Simulator, policies: list[MLPPolicy], episodes: int) -> tuple[float, list[EpisodeResult]]:
    """Episode k: start seed k, network k mod len(policies); wall time and the results."""
    results = []
    t0 = time.perf_counter()
    for seed in range(episodes):
        results.append(sim.run_episode(policies[seed % len(policies)], np.random.default_rng(seed)))
    elapsed = time.perf_counter() - t0
    short = [r.steps for r in results if r.steps != sim.max_steps]
    if short:
        raise RuntimeError(f"expected full-length episodes of {sim.max_steps} steps, got some of {short}")
    return elapsed, results


def time_sonar(sonar: str, episodes: int, repeats: int, policies: list[MLPPolicy]) -> Timing:
    scenario = load_preset("dense", {"goal_radius_m": GOAL_RADIUS_M})
    sim = Simulator(scenario, sonar=sonar)
    sim.run_episode(policies[0], np.random.default_rng(0))  # warm up: numba compile or cache load
    seconds = []
    for _ in range(repeats):
        elapsed, results = run_batch(sim, policies, episodes)
        seconds.append(elapsed)
    time_s = sum(r.time_s for r in results)
    return Timing(
        sonar,
        episodes,
        sum(r.steps for r in results),
        seconds,
        contact_share=sum(r.contact_time_s for r in results) / time_s,
        recovery_share=sum(r.recovery_time_s for r in results) / time_s,
        maxrss_mb=peak_rss_mb(),
    )


def report(t: Timing) -> None:
    spread = ", ".join(f"{s:.3f}" for s in t.seconds)
    print(f"{t.sonar:>9} sonar: {t.episodes} episodes x {t.steps // t.episodes} steps, {len(t.seconds)} reps")
    print(f"           median {t.median_s:.3f} s  (reps: {spread})")
    print(f"           {t.steps_per_s:10.0f} control steps/s")
    print(f"           {t.episodes_per_s:10.2f} episodes/s   ({t.median_s / t.steps * 1e6:.1f} us/step)")
    print(f"           steps in contact {t.contact_share:.0%}, in collision recovery {t.recovery_share:.0%}")
    print(f"           peak RSS so far {t.maxrss_mb:.1f} MB")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=200, help="episodes per repetition, fast sonar")
    ap.add_argument("--reference-episodes", type=int, default=2, help="episodes per repetition, reference")
    ap.add_argument("--repeats", type=int, default=5, help="repetitions, fast sonar (median reported)")
    ap.add_argument("--reference-repeats", type=int, default=3, help="repetitions, reference sonar")
    ap.add_argument("--networks", type=int, default=N_NETWORKS, help="random networks taking turns")
    ap.add_argument("--sonar", choices=("fast", "reference", "both"), default="both")
    ap.add_argument("--cpu", type=int, default=None, help="pin the process to this CPU (default: the first allowed)")
    args = ap.parse_args()

    cpu = args.cpu if args.cpu is not None else min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpu})
    arch = MLPArchitecture()
    rng = np.random.default_rng(PARAMS_SEED)
    policies = [MLPPolicy(arch, init_params(arch, rng)) for _ in range(args.networks)]
    print(
        f"dense, {args.networks} random MLPs 2-{arch.hidden}-1 sigmoid on all 360 paths per step, pinned to CPU {cpu}"
    )
    print(f"peak RSS after imports {peak_rss_mb():.1f} MB")

    timings = {}
    if args.sonar in ("fast", "both"):
        timings["fast"] = time_sonar("fast", args.episodes, args.repeats, policies)
        report(timings["fast"])
    if args.sonar in ("reference", "both"):
        timings["reference"] = time_sonar("reference", args.reference_episodes, args.reference_repeats, policies)
        report(timings["reference"])
    if len(timings) == 2:
        # The reference runs only the first few episodes, whose mix of free driving and contact differs from
        # the long run's; the ratio compares the two sonars on exactly those episodes.
        same = time_sonar("fast", args.reference_episodes, args.repeats, policies)
        ratio = same.steps_per_s / timings["reference"].steps_per_s
        print(
            f"fast / reference on the same {args.reference_episodes} episodes: {ratio:.0f} x "
            f"({same.steps_per_s:.0f} vs {timings['reference'].steps_per_s:.0f} steps/s)"
        )
    if "fast" in timings:
        verdict = "meets" if timings["fast"].episodes_per_s >= TARGET_EPISODES_PER_S else "misses"
        print(f"target >= {TARGET_EPISODES_PER_S:.0f} episodes/s (600 steps) on one core: {verdict}")
    print(f"peak RSS (ru_maxrss) {peak_rss_mb():.1f} MB")


if __name__ == "__main__":
    main()
