"""Where a finding may rest on a choice the paper does not make: each such choice varied over a reasoned range,
a study per choice (at least 10 runs x 2000 episodes), and the finding's own number measured under each value.

- noise model (F12b, F12c, A1): which signals carry the noise. evonav's default disturbs the sonar, both
  actuator commands and the odometry increments at once (sim/noise.py); here each signal alone, on figure 12's
  schedule.
- the fence's gap width (F7a, F7b, F7c): 0.5 m by default (1.7 robot widths); 0.4, 0.6 and 0.7 m.
- neuro-evolution's own settings (F8b): the mutation scale (0.01 by default; 0.003, 0.03), epsilon (0.1: 0.2)
  and figure 4 read literally (no parent credit), all on `dense` beside one rule-based navigator.
- the rule-based navigator's settings (F8b): how much there is to exceed depends on how well it is tuned:
  direct_exponent 4 (1 by default), safe_full_m 1.8 (1.2): the Pioneer's tuning moved both that way.
- the Pioneer's speed map (T1a-T1d): no training; figure 8's networks and the tuned navigator driven in the lab
  under four maps (report.py).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

from learners.reproduction.items import PAPER_EPISODES, RAMP

SENSITIVITY_RUNS = 10


@dataclass(frozen=True)
class Sensitivity:
    name: str
    choice: str
    findings: tuple[str, ...]
    body: dict[str, Any]

    def study(self, runs: int, episodes: int, seed: int) -> dict[str, Any]:
        body = copy.deepcopy(self.body)
        body["base"].update(runs=runs, episodes=episodes, seed=seed)
        return body


def _body(name: str, scenario: dict, learners: list[dict], axis: tuple[str, list]) -> dict[str, Any]:
    return {
        "name": name,
        "base": {"scenario": scenario, "learners": learners, "episodes": PAPER_EPISODES, "runs": SENSITIVITY_RUNS,
                 "seed": 0, "eval_every": 0, "eval_starts": 10},
        "axes": [{"path": axis[0], "values": axis[1]}],
    }  # fmt: skip


RB_NE = [{"kind": "rule-based"}, {"kind": "neuroevolution"}]
ONE_SIGNAL = {
    "sonar only": {"actuators": 0.0, "odometry": 0.0},
    "actuators only": {"sonar": 0.0, "odometry": 0.0},
    "odometry only": {"sonar": 0.0, "actuators": 0.0},
}
# Chosen to fit the session's compute (each variant is 20 000 episodes): hidden units and epsilon 0.05 were left
# out, as earlier 10-run probes moved them least (docs/results.md).
NE_VARIANTS = {
    "ne-scale-0.003": {"mutation_scale": 0.003},
    "ne-scale-0.03": {"mutation_scale": 0.03},
    "ne-epsilon-0.2": {"epsilon": 0.2},
    "ne-literal": {"parent_credit": False},
}
RB_VARIANTS = {
    "rb-direct-4": {"direct_exponent": 4.0},
    "rb-safe-full-1.8": {"safe_full_m": 1.8},
}

SENSITIVITIES: dict[str, Sensitivity] = {
    s.name: s
    for s in (
        Sensitivity(
            "noise-model",
            "which signals carry the noise (figure 12's schedule)",
            ("F12b", "F12c", "A1"),
            _body(
                "sensitivity: noise model",
                {"preset": "dense-noise"},
                RB_NE,
                ("scenario.noise", [{**RAMP, **gains} for gains in ONE_SIGNAL.values()]),
            ),  # fmt: skip
        ),
        Sensitivity(
            "fence-gap",
            "the fence's gap width, m",
            ("F7a", "F7b", "F7c"),
            _body(
                "sensitivity: fence gap",
                {"preset": "fence"},
                RB_NE,
                ("scenario.parameters.gap_width_m", [0.4, 0.6, 0.7]),
            ),  # fmt: skip
        ),
        Sensitivity(
            "neuroevolution-settings",
            "neuro-evolution's mutation scale, epsilon, hidden units and parent credit, on dense",
            ("F8b",),
            _body(
                "sensitivity: neuro-evolution settings",
                {"preset": "dense"},
                [{"kind": "rule-based"}]  # the default network is figure 8's (its first runs have these seeds)
                + [{"kind": "neuroevolution", "label": k, "params": v} for k, v in NE_VARIANTS.items()],
                ("scenario.preset", ["dense"]),
            ),  # fmt: skip
        ),
        Sensitivity(
            "rule-based-settings",
            "the rule-based navigator's direct_exponent and safe_full_m, on dense",
            ("F8b",),
            _body(
                "sensitivity: rule-based settings",
                {"preset": "dense"},
                [{"kind": "rule-based", "label": k, "params": v} for k, v in RB_VARIANTS.items()],
                ("scenario.preset", ["dense"]),
            ),  # fmt: skip
        ),
    )
}
