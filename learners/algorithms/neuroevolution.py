"""The epsilon-greedy neuro-evolution learner: the paper's figure 4 (section 2.3).

    Initialise N networks
    each episode:
        with probability epsilon pick a random network of the population, otherwise the best
        mutate it: add a Cauchy sample, clipped to [-10, 10], to every weight
        drive the episode with the mutant; its fitness is the episode objective
        replace the worst network of the population with the mutant

A network that has not driven yet has no fitness and counts as the worst, so the first N mutants fill the
population; until one has driven, "the best" is a random pick. The population keeps one fitness per network,
the objective of the one episode it drove: the paper's scheme, noisy by design (every episode starts
somewhere else), which is what makes epsilon matter.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal

import numpy as np
from pydantic import Field

from learners.algorithms.base import Learner
from learners.algorithms.mlp import MLPArchitecture, MLPPolicy, init_params
from learners.algorithms.network_params import NetworkParams
from sim.episode import EpisodeResult
from sim.policy import PathQualityPolicy


class NeuroevolutionParams(NetworkParams):
    population: int = Field(20, ge=2, le=500, description="networks in the population (paper: 20)")
    epsilon: float = Field(0.1, ge=0, le=1, description="probability of mutating a random network, not the best")
    mutation_scale: float = Field(
        0.01, gt=0, le=10, description="scale of the Cauchy distribution added to every weight"
    )
    mutation_clip: float = Field(10.0, gt=0, le=100, description="Cauchy samples are clipped to +-this")
    parent_credit: bool = Field(
        True,
        description="also count each mutant's objective as one more evaluation of its parent, whose fitness "
        "becomes the mean of its evaluations (not in figure 4: it keeps one lucky episode from making a "
        "network the best for good)",
    )
    replacement: Literal["always", "if-better"] = Field(
        "always",
        description="always: the mutant replaces the worst network (figure 4); if-better: only when its "
        "objective beats the worst's (a steady-state (mu + 1) evolution strategy)",
    )


class NeuroevolutionLearner(Learner):
    kind = "neuroevolution"
    summary = "epsilon-greedy neuro-evolution of the path-quality network (figure 4)"
    Params = NeuroevolutionParams
    uses_network = True

    def __init__(self, params: NeuroevolutionParams, rng: np.random.Generator) -> None:
        super().__init__(params, rng)
        warm = params.warm_start()
        n = params.population
        if warm is None:
            self.arch = params.architecture()
            self.population = np.stack([init_params(self.arch, rng) for _ in range(n)])
        else:
            # Warm start: the given network and mutants of it, so the search starts around it.
            self.arch, start = warm
            self.population = np.stack([start] + [self._mutate(start) for _ in range(n - 1)])
        self.fitness = np.full(n, -np.inf)
        self.evaluated = np.zeros(n, dtype=bool)
        self.evaluations = np.zeros(n, dtype=np.int64)  # episodes behind each fitness (parent_credit)
        self.mutant: np.ndarray | None = None
        self.parent: int | None = None

    def _mutate(self, params: np.ndarray) -> np.ndarray:
        p = self.params
        noise = p.mutation_scale * self.rng.standard_cauchy(params.shape[0])
        return params + np.clip(noise, -p.mutation_clip, p.mutation_clip)

    def _best_index(self) -> int | None:
        if not self.evaluated.any():
            return None
        return int(np.argmax(self.fitness))

    def policy_for_episode(self) -> PathQualityPolicy:
        best = self._best_index()
        if best is None or self.rng.random() < self.params.epsilon:
            parent = int(self.rng.integers(self.params.population))
        else:
            parent = best
        self.parent = parent
        self.mutant = self._mutate(self.population[parent])
        return MLPPolicy(self.arch, self.mutant)

    def learn(self, result: EpisodeResult) -> None:
        if self.mutant is None:
            raise RuntimeError("learn() without a policy_for_episode() before it")
        r = result.objective
        p = self.parent
        if self.params.parent_credit and p is not None and self.evaluated[p]:
            n = self.evaluations[p]
            self.fitness[p] = (self.fitness[p] * n + r) / (n + 1)
            self.evaluations[p] = n + 1
        # the worst: an unevaluated network first (fitness -inf), else the lowest fitness
        worst = int(np.argmin(self.fitness))
        if self.params.replacement == "if-better" and result.objective <= self.fitness[worst]:
            return
        self.population[worst] = self.mutant
        self.fitness[worst] = r
        self.evaluated[worst] = True
        self.evaluations[worst] = 1

    def enter_world(self, fitness: str, drive: Callable[[PathQualityPolicy, int], EpisodeResult]) -> None:
        """A stage boundary: keep, forget, or measure again in the new world what each network is worth."""
        if fitness == "keep":
            return
        n = self.params.population
        if fitness == "reset":
            self.fitness = np.full(n, -np.inf)
            self.evaluated = np.zeros(n, dtype=bool)
            self.evaluations = np.zeros(n, dtype=np.int64)
        elif fitness == "re-evaluate":
            # The networks as they are, not mutants: the fitness is of the network that stays in the population.
            self.fitness = np.array([drive(MLPPolicy(self.arch, self.population[i]), i).objective for i in range(n)])
            self.evaluated = np.ones(n, dtype=bool)
            self.evaluations = np.ones(n, dtype=np.int64)
        else:
            raise ValueError(f"fitness on transfer {fitness!r}; allowed: keep, reset, re-evaluate")

    def best_network(self) -> tuple[MLPArchitecture, np.ndarray]:
        best = self._best_index()
        return self.arch, self.population[0 if best is None else best].copy()

    def best_policy(self) -> PathQualityPolicy:
        return MLPPolicy(*self.best_network())

    def episode_network(self) -> np.ndarray | None:
        return None if self.mutant is None else self.mutant.copy()

    def policy_for_replay(self, network: np.ndarray | None) -> PathQualityPolicy:
        if network is None:
            raise ValueError("a neuro-evolution episode is replayed with the network that drove it")
        return MLPPolicy(self.arch, network)

    def state_dict(self) -> dict[str, Any]:
        return {
            **super().state_dict(),
            "population": self.population.tolist(),
            "fitness": [None if not e else float(f) for f, e in zip(self.fitness, self.evaluated, strict=True)],
            "evaluations": self.evaluations.tolist(),
            "mutant": None if self.mutant is None else self.mutant.tolist(),
            "parent": self.parent,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        super().load_state_dict(state)
        self.population = np.array(state["population"], dtype=np.float64)
        self.evaluated = np.array([f is not None for f in state["fitness"]])
        self.fitness = np.array([-np.inf if f is None else f for f in state["fitness"]], dtype=np.float64)
        self.evaluations = np.array(state["evaluations"], dtype=np.int64)
        self.mutant = None if state["mutant"] is None else np.array(state["mutant"], dtype=np.float64)
        self.parent = state["parent"]
