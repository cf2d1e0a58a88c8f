"""The native engine (sim/native) gives the reference engine's numbers exactly, part by part and whole.

Each part of a control step is compared with the Python or numba code it transcribes on many random inputs,
then whole episodes: every preset, both platforms, three noise levels, every kind of policy, every recorded
array, and the state of every generator afterwards. Equality is exact (==, zero signs aside), not closeness.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from learners.algorithms.mlp import MLPArchitecture, MLPPolicy, init_params
from learners.algorithms.policy_gradient import StochasticPathPolicy
from learners.algorithms.random_driver import RandomPolicy
from learners.algorithms.rule_based import RuleBasedParams, RuleBasedPolicy
from learners.running.training import RunSpec, execute
from sim import native
from sim.episode import Simulator
from sim.goal_seeking import GoalSeekingPolicy
from sim.native import testing
from sim.platform import PIONEER_3DX
from sim.policy import N_PATHS, PathState
from sim.presets import load_preset
from sim.sonar import ClearanceQuery, FastSonar, nearest_clearance
from sim.state import PathStateBuilder

pytestmark = pytest.mark.skipif(
    not native.available(), reason=f"native engine not built: {native.unavailable_reason()}"
)

PRESETS = ["no-obstacles", "fence", "dense", "dense-noise", "lab", "density"]
PLATFORMS = ["compact", "pioneer-3dx"]
TRAJECTORY = ["true_pose", "estimated_pose", "sonar", "quality", "path", "speed", "recovering", "contact"]
ARCH = MLPArchitecture()


def scenario(preset: str, platform: str):
    sc = load_preset(preset, obstacles=20) if preset == "density" else load_preset(preset)
    return sc.model_copy(update={"platform": platform})


def both(preset: str, platform: str) -> tuple[Simulator, Simulator]:
    sc = scenario(preset, platform)
    return Simulator(sc, engine="reference"), Simulator(sc, engine="native")


def policies(seed: int):
    """Each kind the native engine drives, built twice (one for each engine) from the same seeds."""
    params = init_params(ARCH, np.random.default_rng(seed)) * (1.0 + 2.0 * (seed % 2))
    yield "network", lambda: MLPPolicy(ARCH, params)
    yield "rule-based", lambda: RuleBasedPolicy()
    tuned = RuleBasedParams(direct_exponent=2.5, safe_min_m=0.45, safe_full_m=1.6)
    yield "rule-based tuned", lambda: RuleBasedPolicy(tuned)
    yield "goal-seeking", lambda: GoalSeekingPolicy()
    yield "random", lambda: RandomPolicy(np.random.default_rng(seed + 100))
    yield "softmax", lambda: StochasticPathPolicy(ARCH, params, 0.05, 0.995, np.random.default_rng(seed + 7))


def random_state(rng: np.random.Generator) -> PathState:
    return PathState(distance=rng.uniform(0.0, 5.0, N_PATHS), heading_diff=rng.uniform(-180.0, 180.0, N_PATHS))


# --- the parts ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("platform", PLATFORMS)
def test_the_sonar_and_the_clearance_queries_are_the_numba_kernels(preset: str, platform: str) -> None:
    _, sim = both(preset, platform)
    ring = FastSonar(sim.platform.sonar, sim.obstacles)
    query = ClearanceQuery(sim.obstacles)
    engine = sim.native_engine
    rng = np.random.default_rng(1)
    out = np.zeros(len(sim.platform.sonar.sonars))
    w, h = sim.obstacles.width, sim.obstacles.height
    for _ in range(3000):
        x, y = float(rng.uniform(-0.3, w + 0.3)), float(rng.uniform(-0.3, h + 0.3))
        heading = float(rng.choice([rng.uniform(-math.pi, math.pi), rng.uniform(-50.0, 50.0), 0.0, math.pi / 2]))
        ring.read(x, y, heading, out)
        assert testing.sonar(engine, x, y, heading) == out.tolist()
        assert testing.nearest(engine, x, y) == query.nearest(x, y)
        assert engine.clearance(x, y) == nearest_clearance(sim.obstacles, x, y)


@pytest.mark.parametrize("platform", PLATFORMS)
def test_the_path_state_is_the_reference_state(platform: str) -> None:
    _, sim = both("dense", platform)
    builder = PathStateBuilder(sim.platform)
    rng = np.random.default_rng(2)
    mine = PathState()
    n = len(sim.platform.sonar.sonars)
    for _ in range(3000):
        readings = rng.uniform(0.0, 5.0, n) * rng.choice([0.0, 1.0], n, p=[0.1, 0.9])
        estimate = (float(rng.uniform(-1, 6)), float(rng.uniform(-1, 6)), float(rng.uniform(-30.0, 30.0)))
        if rng.random() < 0.05:  # the destination bearing exactly on a path, or the robot on the destination
            estimate = (
                (sim.destination[0], sim.destination[1] - 1.0, math.pi / 2)
                if rng.random() < 0.5
                else (sim.destination[0], sim.destination[1], 0.0)
            )
        expected = builder.update(readings, estimate, sim.destination)
        testing.path_state(sim.native_engine, readings, estimate, mine)
        assert np.array_equal(mine.distance, expected.distance)
        assert np.array_equal(mine.heading_diff, expected.heading_diff)


def test_each_policy_chooses_the_path_its_python_code_chooses() -> None:
    _, sim = both("dense", "compact")
    rng = np.random.default_rng(3)
    for k in range(300):
        state = random_state(rng)
        if k % 10 == 0:  # ties: every path alike
            state.distance[:] = 4.0
            state.heading_diff[:] = 0.0
        for _name, make in policies(k):
            ref_policy, nat_policy = make(), make()
            q_ref, q_nat = np.zeros(N_PATHS), np.zeros(N_PATHS)
            expected = ref_policy.choose_path(state, q_ref)
            assert testing.choose(sim.native_engine, nat_policy.native(), state, q_nat) == expected
            assert np.array_equal(q_nat, q_ref)
            assert testing.choose(sim.native_engine, nat_policy.native(), state) == ref_policy.choose_path(state)


@pytest.mark.parametrize("hidden", [1, 3, 10, 33])
def test_networks_of_any_size_and_scale_choose_as_the_kernels_do(hidden: int) -> None:
    _, sim = both("dense", "compact")
    rng = np.random.default_rng(hidden)
    for k in range(200):
        arch = MLPArchitecture(hidden=hidden, distance_scale_m=float(rng.choice([1.0, 4.0, 5.5])))
        params = init_params(arch, rng) * float(rng.choice([0.01, 1.0, 30.0]))  # saturated hidden units too
        policy = MLPPolicy(arch, params)
        state = random_state(rng)
        q_ref, q_nat = np.zeros(N_PATHS), np.zeros(N_PATHS)
        expected = policy.choose_path(state, q_ref)
        assert testing.choose(sim.native_engine, policy.native(), state, q_nat) == expected, k
        assert np.array_equal(q_nat, q_ref)


# --- whole episodes ------------------------------------------------------------------------------------


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("platform", PLATFORMS)
def test_every_episode_is_the_reference_episode_to_the_bit(preset: str, platform: str) -> None:
    ref, nat = both(preset, platform)
    compared = 0
    for noise in (0.0, 0.05, 0.3):
        for seed in range(2):
            for name, make in policies(seed):
                p_ref, p_nat = make(), make()
                rng_ref, rng_nat = np.random.default_rng(seed), np.random.default_rng(seed)
                a = ref.run_episode(p_ref, rng_ref, noise_level=noise, record=True)
                b = nat.run_episode(p_nat, rng_nat, noise_level=noise, record=True)
                where = (preset, platform, noise, seed, name)
                assert b == a, where
                for field in TRAJECTORY:
                    assert np.array_equal(getattr(b.trajectory, field), getattr(a.trajectory, field)), (where, field)
                assert rng_nat.bit_generator.state == rng_ref.bit_generator.state, where
                if isinstance(p_ref, RandomPolicy | StochasticPathPolicy):
                    assert p_nat.rng.bit_generator.state == p_ref.rng.bit_generator.state, where
                if isinstance(p_ref, StochasticPathPolicy):
                    assert np.array_equal(p_nat.trace, p_ref.trace), where
                # Unrecorded, the native episode is the same (recording only keeps what happened).
                c = nat.run_episode(make(), np.random.default_rng(seed), noise_level=noise)
                assert c == a, where
                compared += 1
    assert compared == 36


def test_a_policy_without_a_native_form_runs_on_the_reference_loop() -> None:
    class Cautious(RuleBasedPolicy):  # a subclass may choose differently: it is never driven natively
        def path_quality(self, state: PathState) -> np.ndarray:
            return super().path_quality(state) ** 2

    ref, nat = both("dense", "compact")
    assert Cautious().native() is None
    for seed in range(3):
        a = ref.run_episode(Cautious(), np.random.default_rng(seed), record=True)
        b = nat.run_episode(Cautious(), np.random.default_rng(seed), record=True)
        assert a == b
        assert np.array_equal(a.trajectory.true_pose, b.trajectory.true_pose)


@pytest.mark.parametrize("learner", ["random", "rule-based", "neuroevolution", "policy-gradient"])
def test_training_gives_the_same_curves_checkpoints_and_network_on_both_engines(
    learner: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    spec = RunSpec(
        learner=learner, scenario=load_preset("dense-noise"), episodes=60, seed=4, eval_every=20, checkpoint_every=25
    )

    def events(engine: str) -> list[dict]:
        import learners.running.training as training

        monkeypatch.setattr(training, "Simulator", lambda scenario: Simulator(scenario, engine=engine))
        out: list[dict] = []
        execute(spec, out.append)
        return out

    assert events("native") == events("reference")


def test_the_engine_choice_is_checked() -> None:
    sc = load_preset("dense")
    with pytest.raises(ValueError, match="allowed: native, reference"):
        Simulator(sc, engine="fast")
    with pytest.raises(ValueError, match="engine='reference'"):
        Simulator(sc, sonar="reference", engine="native")
    assert Simulator(sc).engine == "native"
    assert Simulator(sc, sonar="reference").engine == "reference"
    assert Simulator(sc, platform=PIONEER_3DX).engine == "native"


# --- the shortcuts that change how, never what ----------------------------------------------------------


def test_the_vectorised_exp_is_the_c_librarys_exp() -> None:
    rng = np.random.default_rng(5)
    x = np.concatenate(
        [
            rng.uniform(-745.0, 709.0, 400_000),
            rng.uniform(-60.0, 20.0, 400_000),  # where the networks' arguments lie
            rng.uniform(-1.0, 1.0, 100_000) * 2.0 ** rng.integers(-70, 0, 100_000),  # tiny, either side of 2^-54
            [0.0, -0.0, 1e-300, -1e-300, 5e-324, 709.7, 709.78, -745.1, -708.4, 512.0, -512.0, 511.9999999999999],
        ]
    )
    out = np.empty_like(x)
    testing.exp(x, out)
    expected = np.array([math.exp(v) for v in x.tolist()])
    assert np.array_equal(out.view(np.uint64), expected.view(np.uint64)), testing.exp_mode()
    big = np.array([710.0, 1e6, np.inf, -np.inf, np.nan, -1e6])
    out = np.empty_like(big)
    testing.exp(big, out)
    assert out[0] == out[1] == out[2] == np.inf and out[3] == out[5] == 0.0 and np.isnan(out[4])


def test_the_vectorised_exp_around_an_element_it_leaves_to_the_c_library() -> None:
    """An argument outside exp.c's range (the softmax's exp(0), every step) anywhere in arrays of any length."""
    rng = np.random.default_rng(6)
    for n in (1, 3, 4, 5, 15, 16, 17, 33, 359, 360, 361):
        for where in {0, n // 2, n - 1, max(n - 5, 0)}:
            x = rng.uniform(-60.0, 20.0, n)
            x[where] = float(rng.choice([0.0, -0.0, 1e-300, 600.0, -800.0, np.nan]))
            out = np.empty_like(x)
            testing.exp(x, out)
            expected = np.array([math.exp(v) if not math.isnan(v) else math.nan for v in x.tolist()])
            assert np.array_equal(out.view(np.uint64), expected.view(np.uint64), equal_nan=False), (n, where)


@pytest.mark.parametrize("platform", PLATFORMS)
def test_the_networks_argmax_by_bounds_is_the_argmax_of_every_path(platform: str) -> None:
    """On states as an episode makes them (path_state from readings and a pose), with ties made on purpose."""
    ref, sim = both("dense", platform)
    builder = PathStateBuilder(sim.platform)
    rng = np.random.default_rng(6)
    n = len(sim.platform.sonar.sonars)
    for k in range(3000):
        arch = MLPArchitecture(hidden=int(rng.choice([1, 2, 10, 17])))
        params = init_params(arch, rng) * float(rng.choice([0.1, 1.0, 5.0, 40.0]))
        if k % 7 == 0:
            params[: arch.hidden] = 0.0  # x0 ignored: sectors tie with each other
        policy = MLPPolicy(arch, params)
        readings = rng.uniform(0.0, 5.0, n)
        if k % 5 == 0:
            readings[:] = float(rng.choice([4.0, 5.0, 0.0]))  # every sector alike
        estimate = (float(rng.uniform(0, 5)), float(rng.uniform(0, 5)), float(rng.uniform(-7.0, 7.0)))
        if k % 11 == 0:  # the destination bearing on a path, or halfway between two
            gx, gy = sim.destination
            estimate = (gx, gy - 1.0, math.radians(90.0 - int(rng.integers(-179, 180)) - 0.5 * (k % 2)))
        state = builder.update(readings, estimate, sim.destination)
        expected = policy.choose_path(state)
        assert testing.choose(sim.native_engine, policy.native(), readings=readings, estimate=estimate) == expected, k
        assert (
            testing.choose(sim.native_engine, policy.native(), readings=readings, estimate=estimate, plain=True)
            == expected
        ), k
