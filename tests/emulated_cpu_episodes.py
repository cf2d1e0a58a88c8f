"""Run under an emulated CPU by tests/test_native_cpus.py: native episodes against reference episodes, there.

The episodes are tests/test_native_engine.py's: its policies (every kind the engine drives) on three worlds.
Prints one JSON object: which build of the native engine runs (sim/native/build.py), what the CPU has, how the
network's exp is computed, and how many episodes were compared and which differed. Both engines run on the same
(emulated) CPU, so numba's kernels, and with them the reference's numbers, are those of that CPU.
"""

from __future__ import annotations

import json

import numpy as np
from test_native_engine import TRAJECTORY, both, policies  # this script's folder is on its path

from sim import native
from sim.native import testing


def main() -> None:
    compared, differed = 0, []
    for preset, platform, noise in [("dense", "compact", 0.0), ("dense-noise", "compact", 0.05),
                                    ("lab", "pioneer-3dx", 0.0)]:  # fmt: skip
        ref, nat = both(preset, platform)
        for name, make in policies(seed=1):
            a = ref.run_episode(make(), np.random.default_rng(3), noise_level=noise, record=True)
            b = nat.run_episode(make(), np.random.default_rng(3), noise_level=noise, record=True)
            same = a == b and all(
                np.array_equal(getattr(a.trajectory, f), getattr(b.trajectory, f)) for f in TRAJECTORY
            )
            compared += 1
            if not same:
                differed.append([preset, platform, noise, name])
    print(json.dumps({"build": native.build_name(), "cpu": testing.cpu_features(), "exp_mode": testing.exp_mode(),
                      "compared": compared, "differed": differed}))  # fmt: skip


if __name__ == "__main__":
    main()
