"""The settings the reproduction varies where the paper is silent: which signals carry noise and how much, the
platform's speed map, the fence's gaps. Each changes what it says and nothing else, on both engines."""

from __future__ import annotations

import numpy as np
import pytest

from learners.algorithms.rule_based import RuleBasedPolicy
from sim import native
from sim.episode import Simulator
from sim.platform import PIONEER_3DX, SpeedMap
from sim.presets import load_preset
from sim.presets.fence import BOX_M

ENGINES = ["reference"] + (["native"] if native.available() else [])


def episodes(scenario, engine: str, noise: float, seeds=range(3)):
    sim = Simulator(scenario, engine=engine)
    return [sim.run_episode(RuleBasedPolicy(), np.random.default_rng(s), noise_level=noise) for s in seeds]


@pytest.mark.parametrize("engine", ENGINES)
def test_noise_on_no_signal_drives_exactly_as_no_noise(engine: str) -> None:
    silent = load_preset("dense", {"noise": {"sonar": 0, "actuators": 0, "odometry": 0}})
    quiet = [(r.objective, r.steps, r.path_length_m) for r in episodes(load_preset("dense"), engine, 0.0)]
    assert [(r.objective, r.steps, r.path_length_m) for r in episodes(silent, engine, 0.1)] == quiet


@pytest.mark.parametrize("engine", ENGINES)
def test_each_signal_alone_is_a_different_noise_model(engine: str) -> None:
    models = {
        name: load_preset("dense", {"noise": gains})
        for name, gains in {
            "all": {},
            "sonar": {"actuators": 0, "odometry": 0},
            "actuators": {"sonar": 0, "odometry": 0},
            "odometry": {"sonar": 0, "actuators": 0},
        }.items()
    }
    outcomes = {name: tuple(r.path_length_m for r in episodes(sc, engine, 0.2)) for name, sc in models.items()}
    assert len(set(outcomes.values())) == 4, outcomes


@pytest.mark.skipif(not native.available(), reason="native engine not built")
def test_both_engines_agree_under_any_noise_model_and_speed_map() -> None:
    sc = load_preset(
        "lab",
        {"noise": {"sonar": 0.5, "actuators": 2.0, "odometry": 0.0},
         "speed_map": {"full_speed_quality": 0.7, "top_speed_fraction": 0.6}},
    )  # fmt: skip
    ref, nat = episodes(sc, "reference", 0.08), episodes(sc, "native", 0.08)
    assert nat == ref


def test_the_speed_map_is_the_platforms_unless_the_scenario_sets_one() -> None:
    assert load_preset("dense").speed_map == SpeedMap()
    assert load_preset("lab").speed_map == PIONEER_3DX.speed_map
    assert load_preset("dense", {"platform": "pioneer-3dx"}).speed_map == PIONEER_3DX.speed_map
    mine = {"full_speed_quality": 0.5, "top_speed_fraction": 0.8}
    assert load_preset("lab", {"speed_map": mine}).speed_map == SpeedMap(**mine)
    # Written out, a stored scenario says which map it drove with, and reads back as the same scenario.
    dumped = load_preset("lab").model_dump(mode="json")
    assert dumped["speed_map"] == PIONEER_3DX.speed_map.model_dump(mode="json")


@pytest.mark.parametrize("engine", ENGINES)
def test_a_slower_speed_map_drives_slower(engine: str) -> None:
    fast = episodes(load_preset("no-obstacles"), engine, 0.0)
    slow = episodes(load_preset("no-obstacles", {"speed_map": {"top_speed_fraction": 0.5}}), engine, 0.0)
    for f, s in zip(fast, slow, strict=True):
        assert f.reached and s.reached
        assert s.steps > f.steps * 1.5


def test_a_bad_speed_map_or_noise_gain_says_what_is_allowed() -> None:
    with pytest.raises(ValueError, match="top_speed_fraction"):
        load_preset("dense", {"speed_map": {"top_speed_fraction": 0}})
    with pytest.raises(ValueError, match="sonar"):
        load_preset("dense", {"noise": {"sonar": -1}})


@pytest.mark.parametrize("gap", [0.35, 0.5, 0.8])
def test_the_fences_gaps_are_the_asked_width(gap: float) -> None:
    xs = sorted(ob.x for ob in load_preset("fence", gap_width_m=gap).obstacles)
    assert len(xs) >= 4
    assert np.allclose(np.diff(xs) - BOX_M, gap)


def test_the_default_fence_is_the_one_the_results_were_measured_on() -> None:
    assert [ob.x for ob in load_preset("fence").obstacles] == [0.4, 1.2, 2.0, 2.8, 3.6, 4.4]
    with pytest.raises(ValueError, match="gap_width_m"):
        load_preset("fence", gap_width_m=0.1)
