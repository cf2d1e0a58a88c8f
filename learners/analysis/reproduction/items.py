"""The paper's figures and table as reproduction items: each an evonav study with the paper's settings.

An item is trained (a study: its `body` is the body of POST /api/studies, so it can be launched and watched from
the dashboard as well) or drawn from another item's runs (`source`): figure 9's paths and table 1's transfer use
figure 8's converged networks, figure 11's curves are figure 10's 20-obstacle point.

The settings where the paper is silent are evonav's defaults (docs/simulator.md, docs/learners.md). Two more are
choices made here, to fit the reproduction's compute, and say so:
- figure 13's noise is figure 12's (5% ramped to 10% over episodes 900-1100): the paper says only "while sensor
  and actuator noise was present";
- greedy evaluations (the learner's best network from 10 fixed starts) run every 250 episodes in figures 6-8,
  where a finding reads them, and not in the sweeps.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

PAPER_RUNS = 40
PAPER_EPISODES = 2000
FIGURE_LEARNERS = ("random", "rule-based", "neuroevolution")
# Section 4.6's schedule: 5% from the start, phased up to 10% over the 200 episodes around the 1000th.
RAMP = {"kind": "ramp", "level": 0.05, "ramp_to": 0.10, "ramp_start": 900, "ramp_end": 1100}
DENSITIES = (0, 5, 10, 15, 20)
NOISE_LEVELS = (0.0, 0.05, 0.10, 0.15, 0.20, 0.25, 0.30)


@dataclass(frozen=True)
class Item:
    name: str
    title: str  # what the paper's figure or table shows
    body: dict[str, Any] | None = None  # the study it trains (None: drawn from `source`)
    source: str | None = None  # the item whose runs it reads

    def study(self, runs: int, episodes: int, seed: int) -> dict[str, Any] | None:
        """The study body at this scale (runs per learner and point, episodes per run), or None."""
        if self.body is None:
            return None
        body = copy.deepcopy(self.body)
        body["base"].update(runs=runs, episodes=episodes, seed=seed)
        return body


def _study(
    name: str,
    scenario: dict[str, Any],
    axis: tuple[str, list[Any]],
    learners: tuple[str, ...] = FIGURE_LEARNERS,
    eval_every: int = 0,
) -> dict[str, Any]:
    return {
        "name": name,
        "base": {
            "scenario": scenario,
            "learners": [{"kind": k} for k in learners],
            "episodes": PAPER_EPISODES,
            "runs": PAPER_RUNS,
            "seed": 0,
            "eval_every": eval_every,
            "eval_starts": 10,
        },
        "axes": [{"path": axis[0], "values": axis[1]}],
    }


def _figure(name: str, preset: str, learners: tuple[str, ...] = FIGURE_LEARNERS, eval_every: int = 0) -> dict:
    # One experiment is a study with one point: its axis names the preset, so the point reads as the figure's.
    return _study(name, {"preset": preset}, ("scenario.preset", [preset]), learners, eval_every)


ITEMS: dict[str, Item] = {
    i.name: i
    for i in (
        Item(
            "fig6", "no obstacles: learning curves", _figure("figure 6: no obstacles", "no-obstacles", eval_every=250)
        ),
        Item("fig7", "fence: learning curves", _figure("figure 7: fence", "fence", eval_every=250)),
        Item("fig8", "dense, 15 obstacles: learning curves", _figure("figure 8: dense", "dense", eval_every=250)),
        Item("fig9", "dense: sample paths of converged policies", source="fig8"),
        Item(
            "fig10",
            "maximum objective against obstacles (0, 5, 10, 15, 20)",
            _study(
                "figure 10: obstacle density", {"preset": "density"}, ("scenario.parameters.obstacles", list(DENSITIES))
            ),  # fmt: skip
        ),
        Item("fig11", "20 obstacles: learning curves", source="fig10"),
        Item(
            "fig12",
            "dense with noise 5% ramped to 10% over episodes 900-1100, with policy gradient",
            _figure("figure 12: dense with noise", "dense-noise", (*FIGURE_LEARNERS, "policy-gradient")),
        ),
        Item(
            "fig13",
            "20 obstacles with noise: learning curves",
            _study(
                "figure 13: 20 obstacles with noise",
                {"preset": "density", "parameters": {"obstacles": 20}, "noise": RAMP},
                ("scenario.parameters.obstacles", [20]),
            ),  # fmt: skip
        ),
        Item(
            "fig14",
            "maximum objective against noise (0% to 30%)",
            _study("figure 14: noise", {"preset": "dense"}, ("scenario.noise.level", list(NOISE_LEVELS))),
        ),
        Item("table1", "the lab: starts A-E, compact and pioneer-3dx, networks of figure 8 unchanged", source="fig8"),
    )
}

# The order they train in: figure 8 first, as figure 9 and table 1 read its networks.
TRAINING_ORDER = ("fig8", "fig6", "fig7", "fig12", "fig10", "fig13", "fig14")


def item_names(only: str | None) -> list[str]:
    """The items `--only` names (comma-separated), in the list's order; all when None. ValueError if unknown."""
    if not only:
        return list(ITEMS)
    asked = [s.strip() for s in only.split(",") if s.strip()]
    unknown = [s for s in asked if s not in ITEMS]
    if unknown or not asked:
        raise ValueError(f"--only {only!r}: unknown item(s) {', '.join(unknown) or '(none given)'}; "
                         f"allowed: {', '.join(ITEMS)}")  # fmt: skip
    return [name for name in ITEMS if name in asked]


def trained_items(names: list[str]) -> list[str]:
    """The studies that must be trained for these items (a derived item needs its source), in training order."""
    needed = {ITEMS[n].source or n for n in names}
    return [n for n in TRAINING_ORDER if n in needed]


# The rule-based navigator tuned for the Pioneer in the lab, with the Pioneer's speed map (sim/platform.py):
# `python scripts/tune_rule_based.py --scenario lab --trials 4 --speed-map` (-8.56 against -30.74 untuned;
# direct_exponent and safe_full_m at the top of the tuner's grid); with --trials 10 the same setting is best (-10.44
# against -30.36).
TUNED_RULE_BASED = {"direct_exponent": 4.0, "safe_min_m": 0.3, "safe_full_m": 2.5}
