"""The policy-gradient learner: OLPOMDP (Baxter & Bartlett, "Infinite-horizon policy-gradient estimation",
2001; Baxter, Bartlett & Weaver 2001), the fourth curve of the paper's figure 12.

The same path-quality network defines a stochastic policy: path i is taken with probability
p_i = softmax(X(theta_i) / temperature). OLPOMDP keeps an eligibility trace of the policy's log-gradient and
moves the parameters along it, scaled by the reward:

    z <- beta z + grad log p(chosen path)        every step
    w <- w + step_size * r * z                   every step

The reward here is the episode objective, paid on the last step (r = 0 before), so the update happens once
per episode; the trace is reset at the start of every episode. With `baseline` on, r is the objective minus a
running average of past objectives: the same gradient in expectation with less variance (an addition to
OLPOMDP, on by default; turn it off for the textbook algorithm).
"""

from __future__ import annotations

from functools import cache
from typing import Any

import numpy as np
from pydantic import Field

from learners.algorithms.base import Learner
from learners.algorithms.mlp import MLPArchitecture, MLPPolicy, forward, init_params, scale_inputs
from learners.algorithms.network_params import NetworkParams
from sim.episode import EpisodeResult
from sim.native import policies as native
from sim.policy import PathQualityPolicy, PathState


class PolicyGradientParams(NetworkParams):
    temperature: float = Field(
        0.05, gt=0, le=10, description="softmax temperature over path qualities; lower is greedier"
    )
    trace_decay: float = Field(0.995, ge=0, le=1, description="beta: eligibility trace discount per step")
    step_size: float = Field(0.001, gt=0, le=10, description="gamma: learning rate")
    baseline: bool = Field(True, description="subtract a running average of past objectives from the reward")
    baseline_rate: float = Field(0.05, gt=0, le=1, description="weight of the newest objective in the average")
    max_update_norm: float = Field(
        10.0, gt=0, le=1000, description="clip each update's norm to this (an objective can be ~-100)"
    )


@cache
def _sample_and_trace():
    """The numba kernel of one OLPOMDP step, imported on first use (the native engine runs without it)."""
    from learners.algorithms.policy_gradient_kernel import sample_and_trace

    return sample_and_trace


class StochasticPathPolicy(PathQualityPolicy):
    """Samples a path from the softmax over qualities and accumulates OLPOMDP's eligibility trace."""

    def __init__(
        self,
        arch: MLPArchitecture,
        params: np.ndarray,
        temperature: float,
        trace_decay: float,
        rng: np.random.Generator,
    ) -> None:
        self.arch = arch
        self.params = params
        self.temperature = temperature
        self.trace_decay = trace_decay
        self.rng = rng
        self.trace = np.zeros(arch.n_params)
        self._hidden = np.zeros((360, arch.hidden))
        self._q = np.zeros(360)

    def begin_episode(self) -> None:
        self.trace[:] = 0.0

    def path_quality(self, state: PathState) -> np.ndarray:
        return forward(self.arch, self.params, scale_inputs(self.arch, state.distance, state.heading_diff))

    def native(self) -> native.NativeSpec | None:
        if type(self) is not StochasticPathPolicy:
            return None
        return native.softmax_network(
            self.arch.hidden,
            self.params,
            self._hidden,
            self._q,
            self.trace,
            1.0 / self.arch.distance_scale_m,
            self.temperature,
            self.trace_decay,
            self.rng,
        )

    def choose_path(self, state: PathState, qualities: np.ndarray | None = None) -> tuple[int, float]:
        i = _sample_and_trace()(
            state.distance,
            state.heading_diff,
            self.params,
            self._hidden,
            self._q,
            1.0 / self.arch.distance_scale_m,
            self.temperature,
            self.rng.random(),
            self.trace_decay,
            self.trace,
        )
        if qualities is not None:
            qualities[:] = self._q
        return i, float(self._q[i])


class PolicyGradientLearner(Learner):
    kind = "policy-gradient"
    summary = "OLPOMDP policy gradient over a softmax of the network's path qualities (figure 12)"
    Params = PolicyGradientParams
    uses_network = True

    def __init__(self, params: PolicyGradientParams, rng: np.random.Generator) -> None:
        super().__init__(params, rng)
        warm = params.warm_start()
        if warm is None:
            self.arch = params.architecture()
            self.weights = init_params(self.arch, rng)
        else:
            self.arch, self.weights = warm
        self.average = 0.0
        self.episodes = 0
        self.policy = StochasticPathPolicy(self.arch, self.weights, params.temperature, params.trace_decay, rng)

    def policy_for_episode(self) -> PathQualityPolicy:
        self.policy.params = self.weights
        return self.policy

    def learn(self, result: EpisodeResult) -> None:
        p = self.params
        r = result.objective
        if p.baseline:
            advantage = r - self.average if self.episodes else 0.0
            self.average += p.baseline_rate * (r - self.average) if self.episodes else r - self.average
        else:
            advantage = r
        update = p.step_size * advantage * self.policy.trace
        norm = float(np.linalg.norm(update))
        if norm > p.max_update_norm:
            update *= p.max_update_norm / norm
        self.weights = self.weights + update
        self.episodes += 1

    def best_network(self) -> tuple[MLPArchitecture, np.ndarray]:
        return self.arch, self.weights.copy()

    def best_policy(self) -> PathQualityPolicy:
        return MLPPolicy(self.arch, self.weights)

    def episode_network(self) -> np.ndarray | None:
        return self.policy.params.copy()

    def policy_for_replay(self, network: np.ndarray | None) -> PathQualityPolicy:
        if network is None:
            raise ValueError("a policy-gradient episode is replayed with the network that drove it")
        p = self.params
        return StochasticPathPolicy(self.arch, network, p.temperature, p.trace_decay, self.rng)

    def state_dict(self) -> dict[str, Any]:
        return {
            **super().state_dict(),
            "weights": self.weights.tolist(),
            "average": self.average,
            "episodes": self.episodes,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        super().load_state_dict(state)
        self.weights = np.array(state["weights"], dtype=np.float64)
        self.average = float(state["average"])
        self.episodes = int(state["episodes"])
