"""The learners learn, the baselines behave as the paper's, and the policy gradient is the right gradient."""

from __future__ import annotations

import numpy as np
import pytest
from oracles import log_softmax_grad, output_and_grad, softmax

from learners.algorithms.mlp import MLPArchitecture, init_params, scale_inputs
from learners.algorithms.registry import LEARNERS, describe_learners, learner_params, make_learner
from learners.algorithms.rule_based import RuleBasedPolicy
from learners.running.training import Run, RunSpec
from sim import Simulator, load_preset


def _curve(kind: str, episodes: int, seed: int, preset: str = "no-obstacles", **params) -> np.ndarray:
    spec = RunSpec(learner=kind, learner_params=params, scenario=load_preset(preset), episodes=episodes, seed=seed)
    run = Run(spec)
    return np.array([run.step().objective for _ in range(episodes)])


def test_neuroevolution_improves_and_beats_the_random_driver():
    seeds = [0, 1, 2]
    ne = np.array([_curve("neuroevolution", 300, s) for s in seeds])
    rnd = np.array([_curve("random", 60, s) for s in seeds])
    first, last = ne[:, :50].mean(), ne[:, -100:].mean()
    assert last > first + 3.0, (first, last)  # clearly better within a few hundred episodes
    assert last > rnd.mean() + 10.0, (last, rnd.mean())


def test_rule_based_reaches_the_destination_in_the_open_arena():
    sim = Simulator(load_preset("no-obstacles"))
    policy = RuleBasedPolicy()
    results = [sim.run_episode(policy, np.random.default_rng(s)) for s in range(40)]
    assert sum(r.reached for r in results) >= 39
    assert np.mean([r.collision_time_s for r in results]) < 0.5


def test_olpomdp_log_softmax_gradient_matches_finite_differences():
    rng = np.random.default_rng(7)
    arch = MLPArchitecture(hidden=4)
    params = init_params(arch, rng) * 2.0
    x = scale_inputs(arch, rng.uniform(0, 4, 360), rng.uniform(-180, 180, 360))
    temperature, chosen = 0.1, 123

    def log_p(theta: np.ndarray) -> float:
        q, _ = output_and_grad(arch, theta, x)
        return float(np.log(softmax(q, temperature)[chosen]))

    q, dq = output_and_grad(arch, params, x)
    analytic = log_softmax_grad(softmax(q, temperature), dq, temperature, chosen)
    h = 1e-6
    numeric = np.array([(log_p(params + h * e) - log_p(params - h * e)) / (2 * h) for e in np.eye(arch.n_params)])
    np.testing.assert_allclose(analytic, numeric, rtol=1e-5, atol=1e-7)


def test_warm_start_starts_from_the_given_network():
    from learners.algorithms.network_file import Network, dumps_json

    arch = MLPArchitecture(hidden=6, distance_scale_m=3.0)
    params = init_params(arch, np.random.default_rng(5))
    doc = __import__("json").loads(dumps_json(Network.from_params(arch, params)))
    ne = make_learner("neuroevolution", {"initial_network": doc}, np.random.default_rng(0))
    assert ne.arch == arch
    np.testing.assert_array_equal(ne.population[0], params)
    assert not np.array_equal(ne.population[1], params)  # the rest are mutants around it
    pg = make_learner("policy-gradient", {"initial_network": doc}, np.random.default_rng(0))
    np.testing.assert_array_equal(pg.best_network()[1], params)


def test_bad_learner_parameters_name_the_field_and_the_range():
    with pytest.raises(ValueError, match="epsilon"):
        learner_params("neuroevolution", {"epsilon": 2})
    with pytest.raises(ValueError, match="allowed: random, rule-based"):
        learner_params("annealing")
    with pytest.raises(ValueError, match="initial_network"):
        make_learner("neuroevolution", {"initial_network": {"format": "nope"}}, np.random.default_rng(0))


def test_every_learner_is_described_with_defaults_and_ranges():
    described = {d["kind"]: d for d in describe_learners()}
    assert set(described) == set(LEARNERS)
    eps = described["neuroevolution"]["parameters"]["properties"]["epsilon"]
    assert eps["default"] == 0.1 and eps["minimum"] == 0 and eps["maximum"] == 1
    assert described["neuroevolution"]["parameters"]["properties"]["population"]["default"] == 20


def test_the_fast_olpomdp_step_equals_the_numpy_reference():
    from learners.algorithms.policy_gradient import StochasticPathPolicy
    from sim.policy import PathState

    rng = np.random.default_rng(3)
    arch = MLPArchitecture(hidden=10)
    for trial in range(20):
        params = init_params(arch, rng) * (1 + trial % 3)
        state = PathState(distance=rng.uniform(0, 5, 360), heading_diff=rng.uniform(-180, 180, 360))
        policy = StochasticPathPolicy(arch, params, temperature=0.05, trace_decay=0.9, rng=np.random.default_rng(trial))
        policy.trace[:] = rng.normal(size=arch.n_params)
        before = policy.trace.copy()
        u = np.random.default_rng(trial).random()
        i, quality = policy.choose_path(state)

        x = scale_inputs(arch, state.distance, state.heading_diff)
        q, dq = output_and_grad(arch, params, x)
        p = softmax(q, 0.05)
        expected = int(np.searchsorted(np.cumsum(p), u, side="right"))
        assert i == expected and quality == pytest.approx(q[i], abs=1e-12)
        np.testing.assert_allclose(policy.trace, 0.9 * before + log_softmax_grad(p, dq, 0.05, i), atol=1e-9)


def _result(objective: float):
    from types import SimpleNamespace

    return SimpleNamespace(objective=objective)


def test_neuroevolution_bookkeeping_parent_credit_and_replacement():
    ne = make_learner("neuroevolution", {"population": 3, "parent_credit": False}, np.random.default_rng(0))
    for r in (-10.0, -20.0, -40.0):  # fill the population: every mutant replaces an unevaluated network
        ne.policy_for_episode()
        ne.learn(_result(r))
    assert sorted(ne.fitness) == [-40.0, -20.0, -10.0]
    # from now on: parent credit, and always the best (-10) as the parent
    ne.params = ne.params.model_copy(update={"epsilon": 0.0, "parent_credit": True})
    ne.policy_for_episode()
    parent = ne.parent
    assert ne.fitness[parent] == -10.0
    ne.learn(_result(-50.0))  # its mutant did badly: the parent's mean falls to (-10 - 50) / 2
    assert ne.fitness[parent] == -30.0 and ne.evaluations[parent] == 2
    assert sorted(ne.fitness) == [-50.0, -30.0, -20.0]  # and the mutant replaced the worst anyway (figure 4)

    strict = make_learner("neuroevolution", {"population": 2, "replacement": "if-better", "parent_credit": False},
                          np.random.default_rng(0))  # fmt: skip
    for r in (-10.0, -20.0):
        strict.policy_for_episode()
        strict.learn(_result(r))
    before = strict.population.copy()
    strict.policy_for_episode()
    strict.learn(_result(-99.0))  # worse than the worst: if-better keeps the population
    np.testing.assert_array_equal(strict.population, before)
    assert sorted(strict.fitness) == [-20.0, -10.0]
