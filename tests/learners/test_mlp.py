"""The path-quality MLP of section 2.3: reference maths, scaling, gradients, the fast argmax."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from oracles import output_and_grad, preactivation_and_grad

from learners.algorithms import mlp, mlp_kernels
from learners.algorithms.mlp import (
    MLPArchitecture,
    MLPPolicy,
    forward,
    forward_pass,
    init_params,
    pack,
    scale_inputs,
    unpack,
)
from sim.policy import N_PATHS, PathState


def _sig(a: float) -> float:
    return 1.0 / (1.0 + math.exp(-a))


def random_state(rng: np.random.Generator, max_distance: float = 5.0) -> PathState:
    return PathState(
        distance=rng.uniform(0.0, max_distance, N_PATHS),
        heading_diff=rng.uniform(-180.0, 180.0, N_PATHS),
    )


def reference_preactivation(arch: MLPArchitecture, params: np.ndarray, state: PathState):
    x = scale_inputs(arch, state.distance, state.heading_diff)
    return forward_pass(arch, params, x).preactivation


# --- architecture and layout -------------------------------------------------------------------


def test_n_params_and_layout_round_trip():
    arch = MLPArchitecture(hidden=3)
    assert arch.n_params == 13
    p = np.arange(13, dtype=float)
    W1, b1, w2, b2 = unpack(p, arch)
    np.testing.assert_array_equal(W1, [[0, 1, 2], [3, 4, 5]])
    np.testing.assert_array_equal(b1, [6, 7, 8])
    np.testing.assert_array_equal(w2, [9, 10, 11])
    assert b2 == 12.0
    np.testing.assert_array_equal(pack(W1, b1, w2, b2), p)


@pytest.mark.parametrize("kwargs", [{"hidden": 0}, {"distance_scale_m": 0.0}, {"hidden": 2.5}])
def test_architecture_rejects_nonsense(kwargs):
    with pytest.raises(ValueError):
        MLPArchitecture(**kwargs)


def test_wrong_parameter_length_is_rejected():
    with pytest.raises(ValueError, match="shape"):
        forward(MLPArchitecture(hidden=2), np.zeros(10), np.zeros((1, 2)))


def test_init_params_is_seeded_and_small():
    arch = MLPArchitecture()
    a = init_params(arch, np.random.default_rng(7))
    b = init_params(arch, np.random.default_rng(7))
    assert a.shape == (arch.n_params,) and a.dtype == np.float64
    np.testing.assert_array_equal(a, b)
    assert np.abs(a).max() < 5.0


# --- the reference forward pass ----------------------------------------------------------------


def test_forward_matches_hand_computation():
    arch = MLPArchitecture(hidden=2)
    # W1 = [[1, -2], [0.5, 3]], b1 = [0.1, -0.2], w2 = [2, -1], b2 = 0.3
    p = np.array([1.0, -2.0, 0.5, 3.0, 0.1, -0.2, 2.0, -1.0, 0.3])
    x = np.array([[0.25, 0.5], [1.0, 0.0]])
    expected = []
    for x0, x1 in x:
        h0 = _sig(1.0 * x0 + 0.5 * x1 + 0.1)
        h1 = _sig(-2.0 * x0 + 3.0 * x1 - 0.2)
        expected.append(_sig(2.0 * h0 - 1.0 * h1 + 0.3))
    q, h = forward(arch, p, x, return_hidden=True)
    np.testing.assert_allclose(q, expected, rtol=1e-14)
    np.testing.assert_allclose(h[0], [_sig(0.25 + 0.25 + 0.1), _sig(-0.5 + 1.5 - 0.2)], rtol=1e-14)


def test_forward_is_stable_for_huge_weights():
    arch = MLPArchitecture(hidden=2)
    p = np.array([1e4, -1e4, 1e4, -1e4, 0, 0, 1e4, -1e4, 0.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        q = forward(arch, p, np.array([[1.0, 1.0], [0.0, 0.0]]))
    assert np.all(np.isfinite(q)) and np.all((q >= 0) & (q <= 1))


# --- input scaling (section 2.1) ---------------------------------------------------------------


def test_scaling_clips_distance_beyond_the_network_scale():
    arch = MLPArchitecture(distance_scale_m=4.0)
    x = scale_inputs(arch, np.array([0.0, 2.0, 4.0, 5.0, 100.0]), np.zeros(5))
    np.testing.assert_array_equal(x[:, 0], [0.0, 0.5, 1.0, 1.0, 1.0])
    # so a 4 m network on a 5 m sonar sees 4.5 m and 5 m as the same "far"
    policy = MLPPolicy(arch, init_params(arch, np.random.default_rng(0)))
    far = PathState(distance=np.full(N_PATHS, 4.5), heading_diff=np.zeros(N_PATHS))
    farther = PathState(distance=np.full(N_PATHS, 5.0), heading_diff=np.zeros(N_PATHS))
    np.testing.assert_array_equal(policy.path_quality(far), policy.path_quality(farther))


def test_scaling_is_symmetric_in_heading():
    arch = MLPArchitecture()
    hd = np.array([-180.0, -90.0, -1.0, 0.0, 1.0, 90.0, 179.999])
    x = scale_inputs(arch, np.ones(7), hd)
    np.testing.assert_array_equal(x[:, 1], np.abs(hd) / 180.0)
    assert x[0, 1] == 1.0


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_quality_is_symmetric_about_the_destination(seed):
    rng = np.random.default_rng(seed)
    arch = MLPArchitecture()
    policy = MLPPolicy(arch, init_params(arch, rng) * 3)
    s = random_state(rng)
    mirrored = PathState(distance=s.distance, heading_diff=-s.heading_diff)
    np.testing.assert_array_equal(policy.path_quality(s), policy.path_quality(mirrored))


# --- gradients for the policy-gradient learner -------------------------------------------------


@pytest.mark.parametrize("which", ["output", "preactivation"])
def test_gradient_matches_central_differences(which):
    rng = np.random.default_rng(3)
    arch = MLPArchitecture(hidden=5)
    p = init_params(arch, rng) * 2
    x = rng.uniform(0, 1, (7, 2))
    f = output_and_grad if which == "output" else preactivation_and_grad
    value, grad = f(arch, p, x)
    assert grad.shape == (7, arch.n_params)
    eps = 1e-6
    numeric = np.empty_like(grad)
    for k in range(arch.n_params):
        d = np.zeros_like(p)
        d[k] = eps
        numeric[:, k] = (f(arch, p + d, x)[0] - f(arch, p - d, x)[0]) / (2 * eps)
    np.testing.assert_allclose(grad, numeric, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(value, forward_pass(arch, p, x)._asdict()[which], rtol=1e-15)


# --- the fast choose_path ----------------------------------------------------------------------


def _near_tie_tolerance(arch: MLPArchitecture, params: np.ndarray) -> float:
    # float32 evaluation error bound-ish: a few ulps of the largest possible |s|
    _, _, w2, b2 = unpack(params, arch)
    return 2e-6 * (abs(b2) + np.abs(w2).sum() + 1.0)


@pytest.mark.parametrize("weight_scale", [0.3, 1.0, 3.0, 10.0])
def test_fast_choice_agrees_with_float64_argmax(weight_scale):
    rng = np.random.default_rng(int(weight_scale * 10))
    arch = MLPArchitecture()
    exact = 0
    trials = 200
    for _ in range(trials):
        params = init_params(arch, rng) * weight_scale
        policy = MLPPolicy(arch, params)
        state = random_state(rng)
        i, quality = policy.choose_path(state)
        s = reference_preactivation(arch, params, state)
        assert isinstance(i, int) and 0 <= i < N_PATHS
        # the chosen path is the reference argmax, or within float32 noise of it (a near-tie)
        assert s[i] >= s.max() - _near_tie_tolerance(arch, params)
        assert quality == pytest.approx(mlp.sigmoid(s[i]), abs=1e-5)
        np.testing.assert_allclose(policy.fast_preactivation(state), s, atol=_near_tie_tolerance(arch, params))
        exact += i == int(np.argmax(s))
    assert exact >= 0.9 * trials


def test_fast_choice_with_the_paper_scale_weights_and_cauchy_mutations():
    # figure 4: Cauchy mutations clipped to [-10, 10] drive weights well outside the initial scale
    rng = np.random.default_rng(11)
    arch = MLPArchitecture()
    params = init_params(arch, rng)
    for _ in range(100):
        params = params + np.clip(rng.standard_cauchy(arch.n_params), -10, 10)
        policy = MLPPolicy(arch, params)
        state = random_state(rng)
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # no float32 exp overflow
            i, quality = policy.choose_path(state)
        s = reference_preactivation(arch, params, state)
        assert s[i] >= s.max() - _near_tie_tolerance(arch, params)
        assert 0.0 <= quality <= 1.0


def test_ties_go_to_the_lowest_index():
    arch = MLPArchitecture()
    flat = MLPPolicy(arch, np.zeros(arch.n_params))  # every path has the same quality, 0.5
    state = random_state(np.random.default_rng(0))
    assert flat.choose_path(state) == (0, 0.5)
    # heading-only network preferring the destination; paths 80 and 100 are mirror images of
    # the destination at 90 degrees, so they tie exactly with a wall dead ahead at path 90
    params = np.zeros(arch.n_params)
    params[arch.hidden] = -5.0  # W1[1, 0]: unit 0 falls with |heading_diff|
    params[3 * arch.hidden] = 1.0  # w2[0]
    params[0] = 2.0  # W1[0, 0]: unit 0 rises with distance (small weights: no saturation)
    dist = np.full(N_PATHS, 4.0)
    dist[81:100] = 0.0
    hd = (np.arange(N_PATHS) - 90.0 + 180.0) % 360.0 - 180.0
    i, _ = MLPPolicy(arch, params).choose_path(PathState(distance=dist, heading_diff=hd))
    assert i == 80


def test_fast_path_length_is_checked():
    arch = MLPArchitecture()
    policy = MLPPolicy(arch, np.zeros(arch.n_params))
    with pytest.raises(ValueError, match="length 360"):
        policy.choose_path(PathState(distance=np.zeros(10), heading_diff=np.zeros(10)))


def test_policy_keeps_its_own_copy_of_the_parameters():
    arch = MLPArchitecture(hidden=2)
    p = np.zeros(arch.n_params)
    policy = MLPPolicy(arch, p)
    p[-1] = 100.0
    assert policy.params[-1] == 0.0
    with pytest.raises(ValueError):
        policy.params[0] = 1.0


def test_non_finite_parameters_are_rejected():
    arch = MLPArchitecture(hidden=2)
    with pytest.raises(ValueError, match="non-finite"):
        MLPPolicy(arch, np.full(arch.n_params, np.nan))


def test_building_policies_does_not_recompile():
    rng = np.random.default_rng(5)
    arch = MLPArchitecture()
    state = random_state(rng)
    MLPPolicy(arch, init_params(arch, rng)).choose_path(state)
    n_hidden = len(mlp_kernels.hidden_kernel.signatures)
    n_output = len(mlp_kernels.output_kernel.signatures)
    for _ in range(20):
        MLPPolicy(arch, init_params(arch, rng)).choose_path(state)
    MLPPolicy(MLPArchitecture(hidden=7, distance_scale_m=5.0), np.zeros(29)).choose_path(state)
    assert len(mlp_kernels.hidden_kernel.signatures) == n_hidden
    assert len(mlp_kernels.output_kernel.signatures) == n_output


def test_other_hidden_sizes_and_scales_work():
    rng = np.random.default_rng(9)
    for hidden, scale in [(1, 1.0), (4, 5.0), (32, 2.5)]:
        arch = MLPArchitecture(hidden=hidden, distance_scale_m=scale)
        params = init_params(arch, rng) * 3
        state = random_state(rng, max_distance=6.0)
        i, _ = MLPPolicy(arch, params).choose_path(state)
        s = reference_preactivation(arch, params, state)
        assert s[i] >= s.max() - _near_tie_tolerance(arch, params)
