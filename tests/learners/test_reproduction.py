"""The reproduction's measures and rules on curves whose answer is known, so a verdict can be trusted."""

from __future__ import annotations

import math

import numpy as np
import pytest

from learners.analysis.reproduction import measures as m
from learners.analysis.reproduction.findings import FINDINGS, Evidence, judge_all
from learners.analysis.reproduction.items import ITEMS, item_names, trained_items
from learners.analysis.reproduction.runs import METRICS, Curves, Point, StudyRuns
from learners.analysis.reproduction.sensitivity import NOISE_VARIANTS, SENSITIVITIES
from server.cli.study import check, plan_of
from sim.noise import NoiseSchedule
from sim.scenario import Scenario

EPISODES = 2000


def curves(label: str, level, runs: int = 12, sd: float = 0.5, seed: int = 0, success: float = 0.9) -> Curves:
    """Curves whose objective at episode e is level(e) plus Gaussian noise of `sd`, per run."""
    rng = np.random.default_rng(seed)
    e = np.arange(EPISODES)
    objective = np.array([np.asarray(level(e), float) + rng.normal(0, sd, EPISODES) for _ in range(runs)])
    arrays = {k: np.zeros_like(objective) for k in METRICS}
    arrays["objective"] = objective
    arrays["reached"] = np.full_like(objective, success)
    k = math.ceil(EPISODES / 10)
    finals = [{"final_performance": float(row[-k:].mean()), "success_rate": success, "collision_time_s": 1.0,
               "greedy_performance": float(row[-k:].mean())} for row in objective]  # fmt: skip
    return Curves(label, label, arrays, finals, [None] * runs, [[]] * runs, list(range(runs)), runs)


def study(item: str, points: list[tuple[dict, dict[str, Curves]]]) -> StudyRuns:
    return StudyRuns(item, item, [Point(i, values, {}, cs) for i, (values, cs) in enumerate(points)])


def judged(ev: Evidence) -> dict[str, str]:
    return {f.id: j.verdict for f, j in judge_all(ev)}


def flat(v: float):
    return lambda e: np.full(e.shape, v)


def test_the_first_and_final_windows_round_up() -> None:
    # 45 episodes: windows of 5 (rounding down would read 4), each run's change from the first to the final one
    objective = np.array([np.arange(45.0), np.r_[np.full(40, 1.0), np.full(5, 3.0)]])
    arrays = {k: np.zeros_like(objective) for k in METRICS} | {"objective": objective}
    c = Curves("random", "random", arrays, [{}, {}], [None, None], [[], []], [0, 1], 2)
    assert m.first_to_final(c) == [40.0, 2.0]
    assert m.final_level(objective[0]) == 42.0


def test_a_line_has_its_slope_and_r_squared_one() -> None:
    groups = [[10 - 2 * x + d for d in (-0.1, 0.0, 0.1)] for x in (0, 5, 10, 15, 20)]
    slope = m.linear_slope([0, 5, 10, 15, 20], groups)
    assert slope.low < -2.0 < slope.high and slope.below(0)
    assert m.r_squared([0, 5, 10], [0, -10, -20]) == pytest.approx(1.0)


def test_convergence_parity_and_peaks_are_read_off_the_mean_curve() -> None:
    rise = curves("ne", lambda e: -30 + 20 * np.minimum(1, e / 600), sd=0.2).arrays["objective"]
    at = m.episodes_to_converge(rise.mean(axis=0))
    assert 480 <= at <= 620  # 90% of the way from -30 to -10 at episode 540, smoothed over 100 episodes
    rb = curves("rb", flat(-10), sd=0.2).arrays["objective"]
    assert 500 <= m.parity_episode(rise.mean(axis=0), rb.mean(axis=0), 1.0) <= 650
    assert m.peak(rise.mean(axis=0)) == pytest.approx(-10, abs=0.2)
    never = curves("ne", flat(-20)).arrays["objective"].mean(axis=0)
    assert math.isnan(m.parity_episode(never, rb.mean(axis=0), 1.0))


def test_plateaus_separate_the_stages_of_learning() -> None:
    def three(e):
        return -40 + 10 * (e > 300) + 10 * (e > 900) + 10 * (e > 1500)

    assert m.stages(curves("ne", three, sd=0.1).arrays["objective"].mean(axis=0)) == 3
    assert m.stages(curves("ne", lambda e: -40 + 30 * np.minimum(1, e / 200), sd=0.1).arrays["objective"].mean(0)) == 1


def test_a_window_longer_than_the_runs_says_what_it_needs() -> None:
    with pytest.raises(ValueError, match="needs episodes 1100-2100; the runs have 2000"):
        m.window(curves("x", flat(0)), 1100, 2100)


def dense(ne_level: float, rb_level: float = -11.0) -> dict[str, StudyRuns]:
    six = {"random": curves("random", flat(-34)), "rule-based": curves("rule-based", flat(-0.6), sd=0.1),
           "neuroevolution": curves("neuroevolution", flat(-1.2), sd=0.3)}  # fmt: skip
    fig6 = study("fig6", [({}, six)])
    fig8 = study("fig8", [({}, {"rule-based": curves("rule-based", flat(rb_level), seed=1),
                                "neuroevolution": curves("neuroevolution", flat(ne_level), seed=2)})])  # fmt: skip
    return {"fig6": fig6, "fig8": fig8}


def test_neuroevolution_exceeding_rule_based_is_reproduced_and_matching_it_is_not() -> None:
    assert judged(Evidence(dense(-8.0)))["F8b"] == "reproduced"
    assert judged(Evidence(dense(-11.0)))["F8b"] in ("not", "partly")
    assert judged(Evidence(dense(-14.0)))["F8b"] == "not"


def noisy(ne_drop: float, rb_drop: float) -> dict[str, StudyRuns]:
    def ramp(level, drop):
        return lambda e: level - drop * np.clip((e - 900) / 200, 0, 1)

    twelve = {"rule-based": curves("rule-based", ramp(-18, rb_drop), seed=3),
              "neuroevolution": curves("neuroevolution", ramp(-15, ne_drop), seed=4)}  # fmt: skip
    fig12 = study("fig12", [({}, twelve)])
    return {"fig12": fig12}


def test_the_ramp_leaving_neuroevolution_unaffected_is_judged_by_its_margin() -> None:
    v = judged(Evidence(noisy(ne_drop=0.0, rb_drop=6.0)))
    assert v["F12b"] == "reproduced" and v["F12c"] == "reproduced"
    v = judged(Evidence(noisy(ne_drop=10.0, rb_drop=6.0)))  # NE falls as far as RB and below it
    assert v["F12b"] == "not" and v["F12c"] == "partly"


def sweep(levels: list[float], ne_at, rb_at, with_random: bool) -> dict[str, StudyRuns]:
    """Figure 14 at these noise levels, with each learner's flat level a function of the noise."""
    points = []
    for i, lv in enumerate(levels):
        cs = {"rule-based": curves("rule-based", flat(rb_at(lv)), seed=10 + i),
              "neuroevolution": curves("neuroevolution", flat(ne_at(lv)), seed=20 + i)}  # fmt: skip
        if with_random:
            cs["random"] = curves("random", flat(-34), seed=30 + i)
        points.append(({"scenario.noise.level": lv}, cs))
    return {"fig14": study("fig14", points)}


def test_figure_14_is_judged_at_the_noise_levels_it_has_with_or_without_a_random_driver() -> None:
    # Best everywhere, holding to 20% and falling away after: reproduced, on the whole sweep and on a part of it.
    def knee(lv):
        return -10 - 5 * lv - 200 * max(0.0, lv - 0.2)

    full = [0.0, 0.05, 0.10, 0.15, 0.20, 0.25, 0.30]
    for levels, with_random in ((full, True), ([0.0, 0.1, 0.2, 0.3], False)):
        (f14,) = [j for f, j in judge_all(Evidence(sweep(levels, knee, lambda lv: -20 - 40 * lv, with_random)))
                  if f.id == "F14"]  # fmt: skip
        assert f14.verdict == "reproduced", f14.measured
        assert set(f14.numbers["ne_above"]) == {str(lv) for lv in levels}

    # Falling fastest first (no knee at 20%), below rule-based from 20% on: partly.
    def early(lv):
        return -10 - 100 * min(lv, 0.2) - 10 * max(0.0, lv - 0.2)

    (f14,) = [j for f, j in judge_all(Evidence(sweep([0.0, 0.1, 0.2, 0.3], early,
                                                     lambda lv: -18 - 20 * lv, False))) if f.id == "F14"]  # fmt: skip
    assert f14.verdict == "partly" and f14.numbers["knee"]["high"] < 0


def test_a_finding_without_its_items_is_not_run_and_one_without_enough_episodes_is_not_judged() -> None:
    verdicts = judged(Evidence({}))
    assert set(verdicts.values()) == {"not run"} and len(verdicts) == len(FINDINGS)
    short = {"fig12": study("fig12", [({}, {"rule-based": curves("rule-based", flat(-18)),
                                            "neuroevolution": curves("neuroevolution", flat(-15))})])}  # fmt: skip
    for c in short["fig12"].only.curves.values():
        c.arrays = {k: v[:, :300] for k, v in c.arrays.items()}
    (f12b,) = [j for f, j in judge_all(Evidence(short)) if f.id == "F12b"]
    assert f12b.verdict == "not judged" and "needs episodes 1100-1300; the runs have 300" in f12b.measured


def test_every_finding_of_the_papers_list_is_judged() -> None:
    ids = {f.id for f in FINDINGS}
    paper = {"A1", "F6a", "F6b", "F6c", "F6d", "F7a", "F7b", "F7c", "F8a", "F8b", "F9", "F10a", "F10b", "F10c",
             "F11", "F12a", "F12b", "F12c", "F12d", "F13", "F14", "T1a", "T1b", "T1c", "T1d"}  # fmt: skip
    assert ids == paper
    for f in FINDINGS:
        assert f.claim and f.rule and set(f.items) <= set(ITEMS)


def test_every_item_and_sensitivity_study_is_a_valid_study_the_service_would_take() -> None:
    for name, item in ITEMS.items():
        body = item.study(40, 2000, 0)
        assert (body is None) == (item.source is not None), name
        if body is not None:
            check(body)
    for s in SENSITIVITIES.values():
        check(s.study(10, 2000, 0))


@pytest.mark.parametrize("variant", NOISE_VARIANTS, ids=lambda v: v.name)
def test_a_noise_variants_studies_change_only_what_it_says(variant) -> None:
    """Figure 12's and figure 14's worlds with the variant's noise fields: every other field as the item's."""

    def worlds(body: dict) -> list[tuple[dict, Scenario]]:
        return [(p.values, Scenario.model_validate(p.scenario)) for p in plan_of(check(body)).points]

    ((_, fig12),) = worlds(ITEMS["fig12"].study(2, 2000, 0))
    fig14 = {v["scenario.noise.level"]: sc for v, sc in worlds(ITEMS["fig14"].study(2, 2000, 0))}
    ramp = [sc for _, sc in worlds(SENSITIVITIES[variant.name].study(2, 2000, 0))]
    sweep = [sc for _, sc in worlds(SENSITIVITIES[f"{variant.name}-sweep"].study(2, 2000, 0))]
    for sc in ramp + sweep:
        assert {k: getattr(sc.noise, k) for k in variant.change} == variant.change
        assert sc.noise != NoiseSchedule(**sc.noise.model_dump(exclude=set(variant.change)))
    every = ramp[0]
    assert every.noise.model_copy(update=NoiseSchedule().model_dump(include=set(variant.change))) == fig12.noise
    assert every.model_copy(update={"noise": fig12.noise}) == fig12
    for sc, gains in zip(ramp[1:], variant.ramp_gains[1:], strict=True):
        assert {k: getattr(sc.noise, k) for k in gains} == gains
    assert sorted(sc.noise.level for sc in sweep) == [0.1, 0.2, 0.3]
    for sc in sweep:
        same = fig14[sc.noise.level]
        assert sc.noise.model_copy(update=NoiseSchedule().model_dump(include=set(variant.change))) == same.noise
        assert sc.model_copy(update={"noise": same.noise}) == same


def test_items_are_chosen_by_name_and_a_derived_item_trains_its_source() -> None:
    assert item_names("fig9,table1") == ["fig9", "table1"]
    assert trained_items(["fig9", "table1", "fig11"]) == ["fig8", "fig10"]
    with pytest.raises(ValueError, match="unknown item.*fig99.*allowed: fig6, fig7"):
        item_names("fig6,fig99")
