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
- the noise model on figure 14's sweep (F14, A1): the noise on the sonar alone, and on the actuators and odometry
  alone, at 10%, 20% and 30% (0% is figure 14's own point: without noise the model does not matter).
- the objective's weights (F8b, F9): gamma, the weight of a second in collision recovery (1 by default): 0.25 and
  4, the way a cautious or a reckless network pays; figure 9's paths are driven with each variant's networks.
- the sonar cone (F8b, F9): 45 degrees by default on `compact` (8 sonars at 45 degree spacing, no gaps); 30
  (the Pioneer's, gaps between cones) and 60 (overlapping cones).
- how the noise is drawn and applied (F12b, F12c, F14, A1), each on figure 12's schedule and on figure 14's sweep
  at 10%, 20% and 30%, every signal carrying it: whether the odometry's noise accumulates (by default it disturbs
  each step's measured motion and builds up in dead reckoning; here the pose is read afresh each step and only
  that reading is disturbed, sim/odometry.py; figure 12's schedule also with the odometry alone), relative or
  absolute (the level x the value, or x the signal's full scale) and the distribution (Gaussian, or uniform of the
  same standard deviation).
- the Pioneer's speed map (T1a-T1d): no training; figure 8's networks and the tuned navigator driven in the lab
  under four maps (report.py).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

from learners.analysis.reproduction.items import PAPER_EPISODES, RAMP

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

# Figure 14's sweep with the noise on some signals only; 0% is figure 14's own point.
SWEEP_MODELS = {
    "sonar only": {"sonar": 1.0, "actuators": 0.0, "odometry": 0.0},
    "actuators and odometry only": {"sonar": 0.0, "actuators": 1.0, "odometry": 1.0},
}
SWEEP_LEVELS = (0.10, 0.20, 0.30)
EVERY_SIGNAL = {"sonar": 1.0, "actuators": 1.0, "odometry": 1.0}


@dataclass(frozen=True)
class NoiseVariant:
    """A way of drawing or applying the noise, run on figure 12's schedule and on figure 14's sweep."""

    name: str
    choice: str
    change: dict[str, Any]  # the fields of sim.noise.NoiseSchedule it sets
    note: str  # what it changes, for the report
    ramp_gains: tuple[dict[str, float], ...] = (EVERY_SIGNAL,)  # figure 12's noise models it runs

    def studies(self) -> list[Sensitivity]:
        ramp = [{**RAMP, **gains, **self.change} for gains in self.ramp_gains]
        sweep = [{"level": lv, **EVERY_SIGNAL, **self.change} for lv in SWEEP_LEVELS]
        on_ramp = _body(f"sensitivity: {self.choice}", {"preset": "dense-noise"}, RB_NE, ("scenario.noise", ramp))
        on_sweep = _body(f"sensitivity: {self.choice}, on figure 14's sweep", {"preset": "dense"}, RB_NE,
                         ("scenario.noise", sweep))  # fmt: skip
        return [
            Sensitivity(self.name, f"{self.choice} (figure 12's schedule)", ("F12b", "F12c"), on_ramp),
            Sensitivity(f"{self.name}-sweep", f"{self.choice}, on figure 14's sweep at 10%, 20% and 30%",
                        ("F14", "A1"), on_sweep),
        ]  # fmt: skip


NOISE_VARIANTS = (
    NoiseVariant("odometry-accumulation", "odometry noise that does not accumulate", {"odometry_accumulates": False},
                 "By default the odometry's noise disturbs each step's measured motion and builds up in dead "
                 "reckoning (the noise-model study's odometry-only row is that alone). Here the pose is read afresh "
                 "each step and only that reading is disturbed: the destination's distance and bearing each by a "
                 "relative error of the level.",
                 (EVERY_SIGNAL, ONE_SIGNAL["odometry only"])),
    NoiseVariant("noise-scale", "absolute noise (the level x each signal's full scale)", {"relative": False},
                 "By default each draw's standard deviation is the level x the value it disturbs. Here it is the "
                 "level x the signal's full scale: the sonar's 4 m range, the top speed and turn rate, a step's "
                 "travel and turn at them (so a standing robot's odometry drifts)."),
    NoiseVariant("noise-distribution", "uniform noise of the same standard deviation", {"distribution": "uniform"},
                 "By default the draws are Gaussian. Here they are uniform with the same standard deviation (no "
                 "tails: bounded by 1.73 x the level)."),
)  # fmt: skip

COLLISION_WEIGHTS = (0.25, 4.0)
SONAR_CONES = (30.0, 60.0)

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
            "noise-model-sweep",
            "which signals carry figure 14's noise, at 10%, 20% and 30%",
            ("F14", "A1"),
            _body(
                "sensitivity: noise model on figure 14's sweep",
                {"preset": "dense"},
                RB_NE,
                ("scenario.noise", [{"level": lv, **gains} for gains in SWEEP_MODELS.values() for lv in SWEEP_LEVELS]),
            ),  # fmt: skip
        ),
        Sensitivity(
            "objective-weights",
            "the objective's weight of a second in collision recovery (gamma)",
            ("F8b", "F9"),
            _body(
                "sensitivity: objective weights",
                {"preset": "dense"},
                RB_NE,
                ("scenario.objective", [{"gamma": g} for g in COLLISION_WEIGHTS]),
            ),  # fmt: skip
        ),
        Sensitivity(
            "sonar-cone",
            "each sonar's cone, full opening in degrees (compact: 45)",
            ("F8b", "F9"),
            _body(
                "sensitivity: sonar cone",
                {"preset": "dense"},
                RB_NE,
                ("scenario.sonar_cone_deg", list(SONAR_CONES)),
            ),  # fmt: skip
        ),
        *(study for variant in NOISE_VARIANTS for study in variant.studies()),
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
