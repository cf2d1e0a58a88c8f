"""The native engine's shortcuts for the random driver and the rule-based navigator change how, never what.

- The random driver's 360 uniform draws a step are made inline from numpy's PCG64 (sim/native/pcg64.c): the
  same draws, the same choice and the same generator state afterwards as Generator.random(out=...), and any
  other bit generator still goes through numpy.
- The rule-based navigator's argmax comes from a few paths a sonar sector, the rest bounded (sim/native/
  sectors.c): the same path and quality as computing all 360 (ties, exponents, P_safe's limits), and where it
  cannot show that, it computes all 360.
- The policy gradient's step keeps its hidden layer a row a unit (sim/native/policy_gradient.c): the same
  choice, qualities, eligibility trace and generator state as the kernel's layout, a row a path.

Each is compared with the engine's plain computation (`plain=True`, `testing.without_shortcuts`, which
tests/test_native_engine.py holds to the reference engine) and with the Python policy itself. Equality is
exact.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from learners.algorithms.mlp import MLPArchitecture, init_params
from learners.algorithms.policy_gradient import StochasticPathPolicy
from learners.algorithms.random_driver import RandomPolicy
from learners.algorithms.rule_based import RuleBasedParams, RuleBasedPolicy
from sim import native
from sim.episode import Simulator
from sim.native import testing
from sim.policy import N_PATHS, PathState
from sim.presets import load_preset
from sim.state import PathStateBuilder

pytestmark = pytest.mark.skipif(
    not native.available(), reason=f"native engine not built: {native.unavailable_reason()}"
)

PRESETS = ["dense", "fence", "lab", "no-obstacles", "density"]
PLATFORMS = ["compact", "pioneer-3dx"]
TRAJECTORY = ["true_pose", "estimated_pose", "sonar", "quality", "path", "speed", "recovering", "contact"]
RULES = [
    RuleBasedParams(),
    RuleBasedParams(direct_exponent=2.5, safe_min_m=0.45, safe_full_m=1.6),
    RuleBasedParams(direct_exponent=4.0, safe_min_m=0.1, safe_full_m=0.5),
    RuleBasedParams(direct_exponent=0.1, safe_min_m=0.0, safe_full_m=3.0),
    RuleBasedParams(direct_exponent=20.0, safe_min_m=1.0, safe_full_m=4.9),
]


def simulator(preset: str = "dense", platform: str = "compact") -> Simulator:
    sc = load_preset(preset, obstacles=20) if preset == "density" else load_preset(preset)
    return Simulator(sc.model_copy(update={"platform": platform}), engine="native")


def counts() -> tuple[int, int]:
    """sectors.c's (answered, declined) since the last call."""
    return testing.sector_counts()


# --- the random driver -------------------------------------------------------------------------------------


def generators(seed: int) -> list[np.random.Generator]:
    """Fresh PCG64 generators, one part-way through its stream with a buffered 32-bit draw (has_uint32)."""
    plain = np.random.default_rng(seed)
    buffered = np.random.default_rng(seed + 1)
    buffered.integers(0, 2**32, size=3, dtype=np.uint32)  # an odd count of 32-bit draws leaves one buffered
    assert buffered.bit_generator.state["has_uint32"] == 1
    advanced = np.random.default_rng(seed + 2)
    advanced.bit_generator.advance(2**100 + seed)
    return [plain, buffered, advanced]


def test_the_inline_draws_are_the_generators_draws() -> None:
    sim = simulator()
    state = PathState()
    for seed in range(300):
        for rng in generators(seed):
            assert testing.draws_inline(sim.native_engine, rng)
            twin = np.random.Generator(np.random.PCG64())
            twin.bit_generator.state = rng.bit_generator.state
            expected = np.zeros(N_PATHS)
            path, quality = RandomPolicy(twin).choose_path(state, expected)
            recorded = np.zeros(N_PATHS)
            if seed % 2:  # recorded: every draw written out
                assert testing.choose(sim.native_engine, native.policies.uniform(rng), state, recorded) == (
                    path,
                    quality,
                )
                assert np.array_equal(recorded, expected)
            else:
                assert testing.choose(sim.native_engine, native.policies.uniform(rng), state) == (path, quality)
            assert rng.bit_generator.state == twin.bit_generator.state
            assert rng.random() == twin.random() and rng.integers(2**32, dtype=np.uint32) == twin.integers(
                2**32, dtype=np.uint32
            )


@pytest.mark.parametrize("bit_generator", [np.random.PCG64DXSM, np.random.MT19937, np.random.Philox, np.random.SFC64])
def test_another_bit_generator_is_drawn_through_numpy(bit_generator) -> None:
    sim = simulator()
    for seed in range(20):
        rng, twin = np.random.Generator(bit_generator(seed)), np.random.Generator(bit_generator(seed))
        assert not testing.draws_inline(sim.native_engine, rng)
        a = sim.run_episode(RandomPolicy(rng), np.random.default_rng(seed), record=True)
        ref = Simulator(sim.scenario, engine="reference")
        b = ref.run_episode(RandomPolicy(twin), np.random.default_rng(seed), record=True)
        assert a == b
        assert np.array_equal(a.trajectory.quality, b.trajectory.quality)
        assert same_state(rng.bit_generator.state, twin.bit_generator.state)


def same_state(a, b) -> bool:
    """Bit generator states equal (MT19937's holds an array)."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same_state(a[k], b[k]) for k in a)
    return bool(np.array_equal(a, b))


# --- the rule-based navigator ---------------------------------------------------------------------------


def episode_like_state(sim: Simulator, rng: np.random.Generator, k: int) -> tuple[np.ndarray, tuple]:
    """Readings and an estimated pose as an episode meets them, with ties and limits made on purpose."""
    n = len(sim.platform.sonar.sonars)
    readings = rng.uniform(0.0, 5.0, n)
    if k % 5 == 0:
        readings[:] = float(rng.choice([5.0, 4.0, 1.2, 0.3, 0.0]))  # every sector alike (or every one blocked)
    elif k % 5 == 1:
        readings = np.round(readings)  # sectors tying with each other
    elif k % 5 == 2:
        readings[rng.integers(n)] = 0.0  # a blocked sector, the others free
    estimate = (float(rng.uniform(0, 5)), float(rng.uniform(0, 5)), float(rng.uniform(-7.0, 7.0)))
    if k % 3 == 0:  # the destination bearing on a path, or halfway between two, or on a sector's edge
        gx, gy = sim.destination
        bearing = int(rng.integers(-179, 181)) - 0.5 * (k % 2)
        estimate = (gx, gy - 1.0, math.radians(90.0 - bearing))
    return readings, estimate


def rule(rng: np.random.Generator, k: int) -> RuleBasedParams:
    if k % 2:
        return RULES[k % len(RULES)]
    low = float(rng.choice([0.0, 0.3, float(rng.uniform(0.0, 2.0))]))
    return RuleBasedParams(
        direct_exponent=float(rng.choice([1.0, 2.5, 4.0, float(rng.uniform(0.1, 20.0))])),
        safe_min_m=low,
        safe_full_m=low + float(rng.choice([0.9, float(rng.uniform(0.01, 5.0))])),
    )


@pytest.mark.parametrize("platform", PLATFORMS)
def test_the_rule_based_argmax_by_sectors_is_the_argmax_of_every_path(platform: str) -> None:
    sim = simulator("dense", platform)
    builder = PathStateBuilder(sim.platform)
    rng = np.random.default_rng(8)
    counts()
    for k in range(4000):
        policy = RuleBasedPolicy(rule(rng, k))
        readings, estimate = episode_like_state(sim, rng, k)
        expected = policy.choose_path(builder.update(readings, estimate, sim.destination))
        spec = policy.native()
        assert testing.choose(sim.native_engine, spec, readings=readings, estimate=estimate) == expected, k
        assert testing.choose(sim.native_engine, spec, readings=readings, estimate=estimate, plain=True) == expected, k
    answered, declined = counts()
    assert answered > 0.85 * (answered + declined)  # the shortcut is what was tested, mostly
    assert declined > 0  # and so is its way out (every sector blocked: a best quality of 0)


SIM_COMPACT = simulator() if native.available() else None


@settings(max_examples=400, deadline=None)
@given(
    readings=st.lists(
        st.sampled_from([0.0, 0.3, 0.45, 1.2, 1.6, 2.0, 5.0]) | st.floats(0.0, 5.0), min_size=8, max_size=8
    ),
    x=st.floats(-1.0, 6.0),
    y=st.floats(-1.0, 6.0),
    heading=st.floats(-7.0, 7.0) | st.sampled_from([0.0, math.pi / 2, -math.pi, math.pi / 4]),
    exponent=st.sampled_from([1.0, 2.5, 4.0]) | st.floats(0.1, 20.0),
    safe_min=st.sampled_from([0.0, 0.3, 0.45]) | st.floats(0.0, 5.0),
    width=st.sampled_from([0.9, 1.15]) | st.floats(0.001, 5.0),
)
def test_the_rule_based_shortcut_on_any_state_path_state_makes(readings, x, y, heading, exponent, safe_min, width):
    sim = SIM_COMPACT
    policy = RuleBasedPolicy(
        RuleBasedParams(direct_exponent=exponent, safe_min_m=safe_min, safe_full_m=safe_min + width)
    )
    readings = np.array(readings)
    expected = policy.choose_path(PathStateBuilder(sim.platform).update(readings, (x, y, heading), sim.destination))
    assert testing.choose(sim.native_engine, policy.native(), readings=readings, estimate=(x, y, heading)) == expected


def test_the_loops_the_shortcut_relies_on_are_checked_elementwise() -> None:
    sim = simulator()
    for exponent in (1.0, 2.5, 4.0, 0.1, 20.0, 2.0, 0.5):
        assert testing.sector_shortcut(sim.native_engine, exponent), (
            exponent
        )  # numpy's loops on this machine: the shortcut is on


# --- whole episodes ------------------------------------------------------------------------------------


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("platform", PLATFORMS)
def test_episodes_with_the_shortcuts_are_the_episodes_without(preset: str, platform: str) -> None:
    """Random and rule-based episodes, recorded and not, every noise level: shortcuts on against off."""
    fast, plain = simulator(preset, platform), simulator(preset, platform)
    testing.without_shortcuts(plain.native_engine)
    counts()
    for noise in (0.0, 0.05, 0.3):
        for seed in range(4):
            makers = [lambda p=p: RuleBasedPolicy(p) for p in RULES[:3]]
            makers.append(lambda s=seed: RandomPolicy(np.random.default_rng(s + 50)))
            for k, make in enumerate(makers):
                record = (seed + k) % 2 == 0
                p_fast, p_plain = make(), make()
                rng_fast, rng_plain = np.random.default_rng(seed), np.random.default_rng(seed)
                a = fast.run_episode(p_fast, rng_fast, noise_level=noise, record=record)
                b = plain.run_episode(p_plain, rng_plain, noise_level=noise, record=record)
                where = (preset, platform, noise, seed, k)
                assert a == b, where
                if record:
                    for field in TRAJECTORY:
                        assert np.array_equal(getattr(a.trajectory, field), getattr(b.trajectory, field)), where
                assert rng_fast.bit_generator.state == rng_plain.bit_generator.state, where
                if isinstance(p_fast, RandomPolicy):
                    assert p_fast.rng.bit_generator.state == p_plain.rng.bit_generator.state, where
    answered, declined = counts()
    assert answered > 1000 and declined <= answered // 100


def test_the_arrival_test_is_math_hypots_answer() -> None:
    """episode.c asks math.hypot only when the C library's hypot cannot settle `distance <= goal radius`."""
    calls = []

    def counted(x: float, y: float) -> float:
        calls.append((x, y))
        return math.hypot(x, y)

    rng = np.random.default_rng(9)
    for _ in range(20000):
        dx, dy = (float(v) for v in rng.uniform(-6.0, 6.0, 2) * 10.0 ** rng.integers(-8, 2, 2))
        d = math.hypot(dx, dy)
        for radius in (d, math.nextafter(d, 0.0), math.nextafter(d, 1.0), d * (1 + 1e-12), d * 0.5, 0.2, 0.0):
            assert testing.arrived(counted, dx, dy, radius) == (math.hypot(dx, dy) <= radius)
    assert testing.arrived(counted, 0.0, 0.0, 0.0) and not testing.arrived(counted, math.nan, 0.0, 0.2)
    assert 0 < len(calls) < 20000 * 7 // 2  # the exact one asked near the radius only


def test_a_random_driver_drawing_from_the_episodes_own_generator() -> None:
    """The policy's inline draws and the noise's draws through numpy interleave on one generator's state."""
    fast, plain = simulator(), simulator()
    testing.without_shortcuts(plain.native_engine)
    for seed in range(6):
        a_rng, b_rng = np.random.default_rng(seed), np.random.default_rng(seed)
        a = fast.run_episode(RandomPolicy(a_rng), a_rng, noise_level=0.05 * (seed % 3), record=seed % 2 == 0)
        b = plain.run_episode(RandomPolicy(b_rng), b_rng, noise_level=0.05 * (seed % 3), record=seed % 2 == 0)
        assert a == b and a_rng.bit_generator.state == b_rng.bit_generator.state


# --- the policy gradient's step --------------------------------------------------------------------------


def stochastic(rng: np.random.Generator, hidden: int, seed: int) -> tuple[list[StochasticPathPolicy], float]:
    """Three policies alike (shortcut, plain, the numba kernel): scales that saturate the hidden units and the
    qualities (q exactly 0 or 1: c_k == 0, skipped), temperatures from greedy to flat, a trace under way."""
    arch = MLPArchitecture(hidden=hidden, distance_scale_m=float(rng.choice([1.0, 4.0, 5.5])))
    params = init_params(arch, rng) * float(rng.choice([0.01, 1.0, 5.0, 30.0, 200.0]))
    if seed % 9 == 0:
        params[:hidden] = 0.0  # x0 ignored: paths tie with each other
    temperature = float(rng.choice([0.05, 0.001, 1.0, 10.0]))
    decay = float(rng.choice([0.995, 0.0, 1.0]))
    trace = rng.normal(size=arch.n_params) * float(seed % 2)
    made = []
    for _ in range(3):
        policy = StochasticPathPolicy(arch, params, temperature, decay, np.random.default_rng(seed))
        policy.trace[:] = trace
        made.append(policy)
    return made, temperature


@pytest.mark.parametrize("hidden", [1, 2, 3, 4, 5, 10, 17, 33])
def test_the_policy_gradients_step_by_units_is_the_kernels_step(hidden: int) -> None:
    sim = SIM_COMPACT
    rng = np.random.default_rng(hidden + 70)
    for k in range(60):
        (fast, plain, kernel), _ = stochastic(rng, hidden, k)
        for step in range(4):  # the trace accumulating over steps
            state = PathState(distance=rng.uniform(0.0, 5.0, N_PATHS), heading_diff=rng.uniform(-180, 180, N_PATHS))
            if (k + step) % 7 == 0:  # every path alike: every quality ties
                state.distance[:] = float(rng.choice([0.0, 4.0]))
                state.heading_diff[:] = 0.0
            q_fast, q_plain, q_kernel = np.zeros(N_PATHS), np.zeros(N_PATHS), np.zeros(N_PATHS)
            expected = kernel.choose_path(state, q_kernel)
            assert testing.choose(sim.native_engine, fast.native(), state, q_fast) == expected, (k, step)
            assert testing.choose(sim.native_engine, plain.native(), state, q_plain, plain=True) == expected, (k, step)
            for got in (fast, plain):
                assert np.array_equal(got.trace.view(np.uint64), kernel.trace.view(np.uint64)), (k, step)
                assert np.array_equal(got._q.view(np.uint64), kernel._q.view(np.uint64)), (k, step)
                assert got.rng.bit_generator.state == kernel.rng.bit_generator.state, (k, step)
            assert np.array_equal(q_fast, q_kernel) and np.array_equal(q_plain, q_kernel), (k, step)


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("platform", PLATFORMS)
def test_policy_gradient_episodes_with_the_shortcuts_are_the_episodes_without(preset: str, platform: str) -> None:
    fast, plain = simulator(preset, platform), simulator(preset, platform)
    testing.without_shortcuts(plain.native_engine)
    rng = np.random.default_rng(71)
    for noise in (0.0, 0.05, 0.3):
        for seed in range(3):
            (p_fast, p_plain, _), _ = stochastic(rng, int(rng.choice([3, 10])), seed)
            record = seed % 2 == 0
            rng_fast, rng_plain = np.random.default_rng(seed), np.random.default_rng(seed)
            a = fast.run_episode(p_fast, rng_fast, noise_level=noise, record=record)
            b = plain.run_episode(p_plain, rng_plain, noise_level=noise, record=record)
            where = (preset, platform, noise, seed)
            assert a == b, where
            if record:
                for field in TRAJECTORY:
                    assert np.array_equal(getattr(a.trajectory, field), getattr(b.trajectory, field)), where
            assert rng_fast.bit_generator.state == rng_plain.bit_generator.state, where
            assert p_fast.rng.bit_generator.state == p_plain.rng.bit_generator.state, where
            assert np.array_equal(p_fast.trace.view(np.uint64), p_plain.trace.view(np.uint64)), where
