"""Run under an emulated CPU by tests/test_native_cpus.py: native episodes against reference episodes, there.

Prints one JSON object: which build of the native engine runs (sim/native/build.py), what the CPU has, how the
network's exp is computed, and how many episodes were compared and which differed. Both engines run on the same
(emulated) CPU, so numba's kernels, and with them the reference's numbers, are those of that CPU.
"""

from __future__ import annotations

import json

import numpy as np

from learners.mlp import MLPArchitecture, MLPPolicy, init_params
from learners.policy_gradient import StochasticPathPolicy
from learners.random_driver import RandomPolicy
from learners.rule_based import RuleBasedPolicy
from sim import native
from sim.episode import Simulator
from sim.presets import load_preset

TRAJECTORY = ["true_pose", "estimated_pose", "sonar", "quality", "path", "speed", "recovering", "contact"]
ARCH = MLPArchitecture()


def policies(seed: int):
    params = init_params(ARCH, np.random.default_rng(seed)) * 3.0
    yield "network", lambda: MLPPolicy(ARCH, params)
    yield "softmax", lambda: StochasticPathPolicy(ARCH, params, 0.05, 0.995, np.random.default_rng(seed + 7))
    yield "rule-based", lambda: RuleBasedPolicy()
    yield "random", lambda: RandomPolicy(np.random.default_rng(seed + 100))


def main() -> None:
    compared, differed = 0, []
    for preset, platform, noise in [("dense", "compact", 0.0), ("dense-noise", "compact", 0.05),
                                    ("lab", "pioneer-3dx", 0.0)]:  # fmt: skip
        sc = load_preset(preset).model_copy(update={"platform": platform})
        ref, nat = Simulator(sc, engine="reference"), Simulator(sc, engine="native")
        for name, make in policies(seed=1):
            a = ref.run_episode(make(), np.random.default_rng(3), noise_level=noise, record=True)
            b = nat.run_episode(make(), np.random.default_rng(3), noise_level=noise, record=True)
            same = a == b and all(
                np.array_equal(getattr(a.trajectory, f), getattr(b.trajectory, f)) for f in TRAJECTORY
            )
            compared += 1
            if not same:
                differed.append([preset, platform, noise, name])
    engine = native.compiled()
    print(json.dumps({"build": native.build_name(), "cpu": engine.cpu_features(), "exp_mode": engine.exp_mode(),
                      "compared": compared, "differed": differed}))  # fmt: skip


if __name__ == "__main__":
    main()
