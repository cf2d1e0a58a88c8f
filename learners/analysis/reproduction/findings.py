"""Every finding of the paper, with the rule that judges it, written before the numbers were looked at.

A finding is judged `reproduced`, `partly` or `not` by its rule; `not run` when an item it needs has no runs,
`not judged` when the runs cannot decide it (too short, too few: the message says what is missing). Rules read
95% intervals over runs (learners/analysis/statistics.py): "A exceeds B" means the interval of A - B lies above 0. The
margins named in a rule were chosen with the rule, before any number of this reproduction was seen.

Learner labels: R random, RB rule-based, NE neuro-evolution, PG policy gradient.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from learners.analysis.reproduction import measures as m
from learners.analysis.reproduction.items import DENSITIES, NOISE_LEVELS
from learners.analysis.reproduction.runs import Curves, StudyRuns
from learners.analysis.statistics import Interval, bootstrap, paired_interval, t_interval, welch_interval

RB, NE, R, PG = "rule-based", "neuroevolution", "random", "policy-gradient"
VERDICTS = ("reproduced", "partly", "not", "not judged", "not run")


class NotRun(Exception):
    """An item the finding needs has no runs."""


@dataclass
class Evidence:
    studies: dict[str, StudyRuns | None]
    table1: dict[str, Any] | None = None
    paths: dict[str, Any] | None = None

    def study(self, item: str) -> StudyRuns:
        s = self.studies.get(item)
        if s is None:
            raise NotRun(item)
        return s

    def curves(self, item: str, label: str, **point: Any) -> Curves:
        s = self.study(item)
        c = (s.point(**point) if point else s.only).curves.get(label)
        if c is None or c.n == 0:
            raise NotRun(f"{item} {label}")
        return c


@dataclass
class Judgement:
    verdict: str
    measured: str
    numbers: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Finding:
    id: str
    where: str
    claim: str  # the paper's words
    rule: str  # how it is judged, stated in advance
    items: tuple[str, ...]
    judge: Callable[[Evidence], Judgement]


def _iv(x: Interval) -> dict[str, float]:
    return {"value": x.value, "low": x.low, "high": x.high, "n": x.n}


def _obj(c: Curves) -> np.ndarray:
    return c.arrays["objective"]


# -- section 4.1, figure 6 -------------------------------------------------------------------------------------


def f6a(ev: Evidence) -> Judgement:
    r = ev.curves("fig6", R)
    change = t_interval(m.first_to_final(r))
    gaps = {le: welch_interval(m.final(ev.curves("fig6", le)), m.final(r)) for le in (RB, NE)}
    flat = change.within(-1.0, 1.0)
    below = all(g.above(0) for g in gaps.values())
    verdict = "reproduced" if flat and below else "partly" if flat or below else "not"
    return Judgement(
        verdict,
        f"random's change from the first to the last 10% {change.text()}; RB - random {gaps[RB].text()}, "
        f"NE - random {gaps[NE].text()}",
        {"change": _iv(change), **{f"{k} - random": _iv(v) for k, v in gaps.items()}},
    )


def f6b(ev: Evidence) -> Judgement:
    rb = t_interval(m.final(ev.curves("fig6", RB)))
    verdict = "reproduced" if rb.within(-2.0, 0.0) else "partly" if rb.value > -2.0 else "not"
    return Judgement(verdict, f"RB's final performance {rb.text()}", {"rule-based": _iv(rb)})


def f6c(ev: Evidence) -> Judgement:
    ne, rb = _obj(ev.curves("fig6", NE)), _obj(ev.curves("fig6", RB))
    e = bootstrap([ne, rb], lambda c: m.parity_episode(c[0], c[1], 1.0))
    verdict = "reproduced" if e.value <= 900 else "partly" if e.value <= 1500 else "not"
    return Judgement(verdict, f"NE within 1.0 of RB from episode {e.text(0)}", {"parity_episode": _iv(e)})


def f6d(ev: Evidence) -> Judgement:
    ne, rb = ev.curves("fig6", NE), ev.curves("fig6", RB)
    gap = welch_interval(m.final(ne), m.final(rb))
    greedy = welch_interval(m.final(ne, "greedy_performance"), m.final(rb))
    closer = abs(greedy.value) < abs(gap.value)
    verdict = "reproduced" if gap.below(0) and closer else "partly" if gap.below(0) or gap.value < 0 else "not"
    return Judgement(
        verdict,
        f"NE - RB over the last 10% {gap.text()}; greedy NE - RB {greedy.text()}",
        {"ne_minus_rb": _iv(gap), "greedy_ne_minus_rb": _iv(greedy)},
    )


# -- section 4.2, figure 7 -------------------------------------------------------------------------------------


def f7a(ev: Evidence) -> Judgement:
    d = welch_interval(m.final(ev.curves("fig7", RB)), m.final(ev.curves("fig6", RB)))
    verdict = "reproduced" if d.within(-2.0, 2.0) else "partly" if abs(d.value) <= 2.0 else "not"
    return Judgement(verdict, f"RB on fence - RB on no-obstacles {d.text()}", {"difference": _iv(d)})


def f7b(ev: Evidence) -> Judgement:
    ne = _obj(ev.curves("fig7", NE))
    stages = m.stages(ne.mean(axis=0))
    verdict = "reproduced" if stages >= 3 else "partly" if stages == 2 else "not"
    return Judgement(verdict, f"{stages} stage(s) of learning in NE's mean curve", {"stages": stages})


def _relative_gap(rb: np.ndarray, ne: np.ndarray) -> Interval:
    """(RB - NE) / abs(RB) over the last 10% of the mean curves, bootstrap interval."""

    def gap(c: list[np.ndarray]) -> float:
        a, b = m.final_level(c[0]), m.final_level(c[1])
        return (a - b) / abs(a) if a != 0 else math.nan

    return bootstrap([rb, ne], gap)


def f7c(ev: Evidence) -> Judgement:
    g = _relative_gap(_obj(ev.curves("fig7", RB)), _obj(ev.curves("fig7", NE)))
    verdict = "reproduced" if g.low <= 0.5 <= g.high or g.within(0.35, 0.65) else "partly" if g.above(0) else "not"
    return Judgement(verdict, f"NE below RB by {g.text(2)} of RB (the paper: 0.5)", {"relative_gap": _iv(g)})


# -- section 4.3, figure 8 -------------------------------------------------------------------------------------


def f8a(ev: Evidence) -> Judgement:
    dense, fence = _obj(ev.curves("fig8", NE)), _obj(ev.curves("fig7", NE))
    d = bootstrap([dense, fence], lambda c: m.episodes_to_converge(c[0]) - m.episodes_to_converge(c[1]))
    verdict = "reproduced" if d.below(0) else "partly" if d.value < 0 else "not"
    return Judgement(verdict, f"episodes to 90% of the final level, dense - fence: {d.text(0)}", {"difference": _iv(d)})


def f8b(ev: Evidence) -> Judgement:
    gap = welch_interval(m.final(ev.curves("fig8", NE)), m.final(ev.curves("fig8", RB)))
    reduced = welch_interval(m.final(ev.curves("fig8", RB)), m.final(ev.curves("fig6", RB)))
    verdict = "reproduced" if gap.above(0) and reduced.below(0) else "partly" if gap.value > 0 else "not"
    return Judgement(
        verdict,
        f"NE - RB over the last 10% {gap.text()}; RB dense - RB no-obstacles {reduced.text()}",
        {"ne_minus_rb": _iv(gap), "rb_reduction": _iv(reduced)},
    )


# -- section 4.4, figure 9 -------------------------------------------------------------------------------------


def f9(ev: Evidence) -> Judgement:
    if ev.paths is None:
        raise NotRun("fig9")
    p = ev.paths
    out = {}
    for metric in ("path_length_m", "mean_clearance_m"):
        ne = [float(np.mean([net[s][metric] for net in p["neuroevolution"]])) for s in range(p["starts"])]
        rb = [p["rule-based"][s][metric] for s in range(p["starts"])]
        out[metric] = paired_interval(ne, rb)
    shorter, closer = out["path_length_m"].below(0), out["mean_clearance_m"].below(0)
    verdict = "reproduced" if shorter and closer else "partly" if shorter or closer else "not"
    return Judgement(
        verdict,
        f"NE - RB from the same {p['starts']} starts: path length {out['path_length_m'].text(2, ' m')}, "
        f"mean clearance to obstacles {out['mean_clearance_m'].text(3, ' m')}",
        {k: _iv(v) for k, v in out.items()},
    )


# -- section 4.5, figures 10 and 11 ------------------------------------------------------------------------------


def _by_density(ev: Evidence, label: str) -> list[Curves]:
    return [ev.curves("fig10", label, obstacles=k) for k in DENSITIES]


def f10a(ev: Evidence) -> Judgement:
    out, falls = {}, []
    for label in (R, RB, NE):
        cs = _by_density(ev, label)
        drop = bootstrap([_obj(cs[0]), _obj(cs[-1])], lambda c: m.peak(c[1]) - m.peak(c[0]))
        out[label] = drop
        falls.append(drop.below(0))
    verdict = "reproduced" if all(falls) else "partly" if any(falls) else "not"
    text = "; ".join(f"{k}: maximum at 20 - at 0 obstacles {v.text()}" for k, v in out.items())
    return Judgement(verdict, text, {k: _iv(v) for k, v in out.items()})


def f10b(ev: Evidence) -> Judgement:
    cs = _by_density(ev, RB)
    finals = [m.final(c) for c in cs]
    slope = m.linear_slope(DENSITIES, finals)
    r2 = m.r_squared(DENSITIES, [t_interval(f).value for f in finals])
    verdict = "reproduced" if slope.below(0) and r2 >= 0.8 else "partly" if slope.below(0) else "not"
    return Judgement(
        verdict, f"RB's final performance per obstacle {slope.text(3)} (R^2 of a line {r2:.2f})",
        {"slope": _iv(slope), "r2": r2},
    )  # fmt: skip


def f10c(ev: Evidence) -> Judgement:
    cs = _by_density(ev, NE)
    o0, o15, o20 = _obj(cs[0]), _obj(cs[3]), _obj(cs[4])
    steep = bootstrap([o0, o15, o20], lambda c: (m.peak(c[1]) - m.peak(c[2])) - (m.peak(c[0]) - m.peak(c[1])))
    success = t_interval(m.final(cs[4], "success_rate"))
    verdict = "reproduced" if steep.above(0) and success.value < 1 else "partly" if steep.value > 0 else "not"
    return Judgement(
        verdict,
        f"NE's drop from 15 to 20 obstacles minus its drop from 0 to 15 {steep.text()}; "
        f"NE's success rate at 20 {success.text(2)}",
        {"steeper": _iv(steep), "success_at_20": _iv(success)},
    )


def f11(ev: Evidence) -> Judgement:
    out = {}
    for label in (RB, NE):
        out[label] = welch_interval(m.final(ev.curves("fig10", label, obstacles=20)),
                                  m.final(ev.curves("fig10", label, obstacles=15)))  # fmt: skip
    broke = [v.below(0) and v.value < -0.25 * abs(t_interval(m.final(ev.curves("fig10", k, obstacles=15))).value)
             for k, v in out.items()]  # fmt: skip
    verdict = "reproduced" if all(broke) else "partly" if any(v.below(0) for v in out.values()) else "not"
    text = "; ".join(f"{k}: 20 - 15 obstacles {v.text()}" for k, v in out.items())
    return Judgement(verdict, text + " (broken down: more than 25% below the 15-obstacle level)",
                     {k: _iv(v) for k, v in out.items()})  # fmt: skip


# -- section 4.6, figure 12 ------------------------------------------------------------------------------------


def f12a(ev: Evidence) -> Judgement:
    noisy, clean = ev.curves("fig12", NE), ev.curves("fig8", NE)
    below = welch_interval(m.window(noisy, 100, 900), m.window(clean, 100, 900))
    slower = bootstrap([_obj(noisy)[:, :900], _obj(clean)[:, :900]],
                         lambda c: m.episodes_to_converge(c[0]) - m.episodes_to_converge(c[1]))  # fmt: skip
    verdict = "reproduced" if below.below(0) and slower.value > 0 else "partly" if below.below(0) else "not"
    return Judgement(
        verdict,
        f"NE with 5% noise - without, episodes 100-900: {below.text()}; episodes to 90% of the level at 900, "
        f"noisy - clean: {slower.text(0)}",
        {"below": _iv(below), "slower": _iv(slower)},
    )


def _ramp_change(c: Curves) -> Interval:
    return paired_interval(m.window(c, 1100, 1300), m.window(c, 700, 900))


def f12b(ev: Evidence) -> Judgement:
    ne = ev.curves("fig12", NE)
    change = _ramp_change(ne)
    margin = 0.10 * abs(t_interval(m.window(ne, 700, 900)).value)
    verdict = "reproduced" if change.within(-margin, margin) else "partly" if abs(change.value) <= margin else "not"
    return Judgement(
        verdict,
        f"NE's mean over episodes 1100-1300 - 700-900: {change.text()} (margin +-{margin:.2f}, 10% of its level)",
        {"change": _iv(change), "margin": margin},
    )


def f12c(ev: Evidence) -> Judgement:
    rb, ne = ev.curves("fig12", RB), ev.curves("fig12", NE)
    rb_change = _ramp_change(rb)
    after = welch_interval(m.window(ne, 1100, ne.episodes), m.window(rb, 1100, rb.episodes))
    verdict = (
        "reproduced" if rb_change.below(0) and after.above(0) else "partly" if rb_change.below(0) or after.above(0)
        else "not"
    )  # fmt: skip
    return Judgement(
        verdict,
        f"RB's change across the ramp {rb_change.text()}; NE - RB after it (episodes 1100 on) {after.text()}",
        {"rb_change": _iv(rb_change), "ne_minus_rb_after": _iv(after)},
    )


def f12d(ev: Evidence) -> Judgement:
    pg = t_interval(m.final(ev.curves("fig12", PG)))
    return Judgement("reproduced", f"PG's curve is on figure 12; its final performance {pg.text()}", {"pg": _iv(pg)})


# -- section 4.7, figures 13 and 14 ------------------------------------------------------------------------------


def f13(ev: Evidence) -> Judgement:
    out = {}
    for label in (RB, NE):
        out[label] = welch_interval(m.final(ev.curves("fig13", label, obstacles=20)),
                                  m.final(ev.curves("fig10", label, obstacles=15)))  # fmt: skip
    verdict = "reproduced" if all(v.below(0) for v in out.values()) else "partly" if any(
        v.below(0) for v in out.values()) else "not"  # fmt: skip
    text = "; ".join(f"{k}: 20 obstacles with noise - 15 without {v.text()}" for k, v in out.items())
    return Judgement(verdict, text, {k: _iv(v) for k, v in out.items()})


def _noise_levels(ev: Evidence) -> list[float]:
    """Figure 14's noise levels that have a point (all seven in the item; a sensitivity study may run fewer)."""
    s = ev.study("fig14")
    return [lv for lv in NOISE_LEVELS if any(p.values.get("scenario.noise.level") == lv for p in s.points)]


def f14(ev: Evidence) -> Judgement:
    above = {}
    for level in _noise_levels(ev):
        ne = _obj(ev.curves("fig14", NE, level=level))
        # The best other learner: random and rule-based (a sensitivity study may run rule-based alone).
        present = [k for k in (RB, R) if ev.study("fig14").point(level=level).curves.get(k) is not None]
        others = [_obj(ev.curves("fig14", k, level=level)) for k in present]
        above[level] = bootstrap([ne, *others], lambda c: m.peak(c[0]) - max(m.peak(x) for x in c[1:]))
    best_everywhere = all(v.above(0) for v in above.values())
    cs = {lv: _obj(ev.curves("fig14", NE, level=lv)) for lv in (0.0, 0.2, 0.3)}
    # Per percentage point of noise: the fall beyond 20% minus the fall up to 20%.
    knee = bootstrap([cs[0.0], cs[0.2], cs[0.3]],
                       lambda c: (m.peak(c[1]) - m.peak(c[2])) / 10 - (m.peak(c[0]) - m.peak(c[1])) / 20)  # fmt: skip
    count = sum(v.above(0) for v in above.values())
    verdict = "reproduced" if best_everywhere and knee.above(0) else "partly" if count or knee.above(0) else "not"
    text = ", ".join(f"{lv:.0%}: {v.text()}" for lv, v in above.items())
    return Judgement(
        verdict,
        f"NE's maximum - the best other's, by noise level: {text}; NE's fall per point of noise beyond 20% - "
        f"up to 20%: {knee.text(3)}",
        {"ne_above": {str(k): _iv(v) for k, v in above.items()}, "knee": _iv(knee)},
    )


# -- the abstract -----------------------------------------------------------------------------------------------


def a1(ev: Evidence) -> Judgement:
    cases: dict[str, tuple[Curves, Curves]] = {
        "dense": (ev.curves("fig8", RB), ev.curves("fig8", NE)),
        "dense with noise": (ev.curves("fig12", RB), ev.curves("fig12", NE)),
    }
    for k in DENSITIES[2:]:
        cases[f"{k} obstacles"] = (ev.curves("fig10", RB, obstacles=k), ev.curves("fig10", NE, obstacles=k))
    for lv in [lv for lv in _noise_levels(ev) if lv > 0]:
        cases[f"noise {lv:.0%}"] = (ev.curves("fig14", RB, level=lv), ev.curves("fig14", NE, level=lv))
    gains = {name: bootstrap([_obj(rb), _obj(ne)], _advantage) for name, (rb, ne) in cases.items()}
    best = max(gains, key=lambda k: gains[k].value)
    g = gains[best]
    verdict = "reproduced" if g.above(0) and g.value >= 0.4 else "partly" if g.above(0) else "not"
    return Judgement(
        verdict,
        f"NE's largest advantage over RB, (NE - RB) / abs(RB) over the last 10%: {g.text(2)} in {best}; "
        + ", ".join(f"{k} {v.value:+.0%}" for k, v in gains.items()),
        {k: _iv(v) for k, v in gains.items()},
    )


def _advantage(c: list[np.ndarray]) -> float:
    rb, ne = m.final_level(c[0]), m.final_level(c[1])
    return (ne - rb) / abs(rb) if rb != 0 else math.nan


# -- section 5, table 1 -----------------------------------------------------------------------------------------


def _trial_values(rows: dict[str, list], what: int = 0) -> list[float]:
    return [t[what] for label in sorted(rows) for t in rows[label]]


def _table(ev: Evidence) -> dict[str, Any]:
    if ev.table1 is None:
        raise NotRun("table1")
    return ev.table1


def t1a(ev: Evidence) -> Judgement:
    t = _table(ev)
    default = _trial_values(t["rule-based, default, pioneer-3dx (untuned speed map)"]["trials"])
    tuned = _trial_values(t["rule-based, tuned, pioneer-3dx"]["trials"])
    sim = _trial_values(t["rule-based, default, compact"]["trials"])
    gain = paired_interval(tuned, default)
    similar = paired_interval(tuned, sim)
    verdict = "reproduced" if gain.above(0) and abs(similar.value) <= 3 else "partly" if gain.above(0) else "not"
    return Judgement(
        verdict,
        f"RB on the Pioneer, tuned - default (paired trials): {gain.text()}; tuned Pioneer - default compact: "
        f"{similar.text()}",
        {"tuning_gain": _iv(gain), "tuned_vs_sim": _iv(similar)},
    )


def _network_means(per_network: list[dict[str, list]]) -> list[float]:
    return [float(np.mean(_trial_values(rows))) for rows in per_network]


def t1b(ev: Evidence) -> Judgement:
    t = _table(ev)
    rb = float(np.mean(_trial_values(t["rule-based, tuned, pioneer-3dx"]["trials"])))
    nets = t_interval(_network_means(t["neuro-evolution, every network, pioneer-3dx"]["networks"]))
    best = paired_interval(_trial_values(t["neuro-evolution, best network, pioneer-3dx"]["trials"]),
                    _trial_values(t["rule-based, tuned, pioneer-3dx"]["trials"]))  # fmt: skip
    shifted = Interval(nets.value - rb, nets.low - rb, nets.high - rb, nets.n)
    verdict = "reproduced" if shifted.value >= -2.0 and shifted.high >= 0 else "partly" if best.high >= 0 else "not"
    return Judgement(
        verdict,
        f"on the Pioneer, untrained for it: NE's networks (mean over networks) - tuned RB {shifted.text()}; "
        f"the best network - tuned RB (paired trials) {best.text()}",
        {"networks_minus_rb": _iv(shifted), "best_minus_rb": _iv(best)},
    )


PAPER_TABLE1 = {
    "rule-based, sim": [(-8.8, 0.3), (-11.4, 1.0), (-9.5, 0.4), (-8.1, 0.1), (-6.5, 0.2)],
    "rule-based, real": [(-8.2, 0.4), (-8.1, 0.3), (-8.3, 0.3), (-8.6, 0.3), (-7.1, 0.4)],
    "neuro-evolution, sim": [(-12.9, 2.7), (-9.1, 2.5), (-6.4, 0.4), (-6.2, 0.2), (-3.5, 0.2)],
    "neuro-evolution, real": [(-5.6, 0.5), (-6.9, 1.1), (-5.4, 0.2), (-6.2, 0.3), (-5.9, 0.8)],
}


def t1c(ev: Evidence) -> Judgement:
    t = _table(ev)
    ne = t["neuro-evolution, best network, pioneer-3dx"]["trials"]
    rb = t["rule-based, tuned, pioneer-3dx"]["trials"]
    labels = sorted(ne)
    agree, close = 0, 0
    for k, label in enumerate(labels):
        ne_m, rb_m = np.mean([x[0] for x in ne[label]]), np.mean([x[0] for x in rb[label]])
        paper_ne, paper_rb = PAPER_TABLE1["neuro-evolution, real"][k][0], PAPER_TABLE1["rule-based, real"][k][0]
        agree += (ne_m > rb_m) == (paper_ne > paper_rb)
        close += 0.5 <= ne_m / paper_ne <= 2.0 and 0.5 <= rb_m / paper_rb <= 2.0
    verdict = "reproduced" if agree >= 4 and close >= 4 else "partly" if agree >= 3 else "not"
    return Judgement(
        verdict,
        f"the Pioneer rows: NE (best network) against tuned RB ordered as in the paper at {agree} of 5 starts; "
        f"both within a factor 2 of the paper's numbers at {close} of 5",
        {"order_agrees": agree, "within_factor_2": close},
    )


def t1d(ev: Evidence) -> Judgement:
    t = _table(ev)
    networks = t["neuro-evolution, every network, pioneer-3dx"]["networks"]
    ne = [float(np.mean(_trial_values(rows, 1))) for rows in networks]
    rb = _trial_values(t["rule-based, tuned, pioneer-3dx"]["trials"], 1)
    ne_i, rb_i = t_interval(ne), t_interval(rb)
    diff = welch_interval(ne, rb)
    ratio = ne_i.value / rb_i.value if rb_i.value > 0 else math.nan
    short = ne_i.value < 10 and rb_i.value < 10
    less = diff.value <= 0
    verdict = "reproduced" if short and less else "partly" if short or less else "not"
    return Judgement(
        verdict,
        f"time in collision recovery per episode on the Pioneer: NE {ne_i.text(1, ' s')} (over networks), "
        f"tuned RB {rb_i.text(1, ' s')}; NE / RB {ratio:.2f} (the paper: 0.91, both under 10 s)",
        {"ne": _iv(ne_i), "rb": _iv(rb_i), "ratio": ratio},
    )


FINDINGS: list[Finding] = [
    Finding(
        "A1",
        "abstract",
        'neuro-evolution "can produce up to 50% better performance than reactive algorithms '
        'in complex domains ... particularly when facing significant sensor and actuator signal noise"',
        "the largest (NE - RB) / abs(RB) over the last 10% across dense, 10-20 obstacles, dense with noise and "
        "noise 5-30%, bootstrap 95% CI: reproduced when it lies above 0 and is at least 0.4; partly when above 0",
        ("fig8", "fig10", "fig12", "fig14"),
        a1,
    ),
    Finding(
        "F6a",
        "4.1, fig 6",
        '"the random driver sets a good baseline by taking random actions"',
        "random's change from its first to its last 10% of episodes within +-1.0 (flat), and RB and NE above "
        "it (Welch CI > 0): reproduced when both, partly when one",
        ("fig6",),
        f6a,
    ),
    Finding(
        "F6b",
        "4.1, fig 6",
        'rule-based "does very well as all starting positions produce direct paths"',
        "RB's final performance (last 10%) CI within [-2, 0]; partly when only its mean is above -2",
        ("fig6",),
        f6b,
    ),
    Finding(
        "F6c",
        "4.1, fig 6",
        'neuro-evolution "performing statistically similar to the rule-based driver within approximately 600 episodes"',
        "the first episode from which NE's mean curve (100-episode moving mean) "
        "never falls more than 1.0 below RB's, bootstrap CI: reproduced at 900 or before, partly by 1500",
        ("fig6",),
        f6c,
    ),
    Finding(
        "F6d",
        "4.1, fig 6",
        'after convergence neuro-evolution\'s mean is "below rule-based navigation" (epsilon exploration)',
        "NE - RB over the last 10% below 0 (Welch CI) and NE's greedy evaluation "
        "closer to RB: reproduced; partly when only the first (or only its mean is below)",
        ("fig6",),
        f6d,
    ),
    Finding(
        "F7a",
        "4.2, fig 7",
        '"The rule-based driver performs consistent to the previous situation"',
        "RB on fence - RB on no-obstacles (last 10%) CI within +-2.0; partly when only its mean is",
        ("fig6", "fig7"),
        f7a,
    ),
    Finding(
        "F7b",
        "4.2, fig 7",
        '"The neuro-evolution algorithm learning curve is damped ... three stages of learning"',
        "stages in NE's mean curve: rises of at least 10% of its whole rise separated by "
        "plateaus (at least 150 episodes moving less than 5% of it): 3 or more reproduced, 2 partly",
        ("fig7",),
        f7b,
    ),
    Finding(
        "F7c",
        "4.2, fig 7",
        'neuro-evolution "converges to a solution 50% lower than that of the rule-based navigator"',
        "(RB - NE) / abs(RB) over the last 10%, bootstrap CI: reproduced when it contains 0.5 or "
        "lies in [0.35, 0.65]; partly when above 0",
        ("fig7",),
        f7c,
    ),
    Finding(
        "F8a",
        "4.3, fig 8",
        'neuro-evolution "learns more quickly than in the situational experiments"',
        "episodes for NE's mean curve to make 90% of its way to its final level, dense - fence, bootstrap CI: "
        "reproduced below 0, partly when only its value is",
        ("fig7", "fig8"),
        f8a,
    ),
    Finding(
        "F8b",
        "4.3, fig 8",
        'neuro-evolution "exceeds the reduced performance of rule-based navigation"',
        "NE - RB over the last 10% above 0 (Welch CI) and RB on dense below RB on no-obstacles: reproduced; "
        "partly when NE's mean is above RB's",
        ("fig6", "fig8"),
        f8b,
    ),
    Finding(
        "F9",
        "4.4, fig 9",
        'rule-based favours obstacle avoidance ("the midpoint between two obstacles is '
        'chosen as often as possible"); neuro-evolution "learns to favor directness slightly more than '
        'safety, traversing as close to obstacles as is safe"',
        "from the same 20 starts in dense, NE "
        "(mean over figure 8's networks) - RB, paired t CI: path length below 0 and mean clearance to "
        "obstacles below 0: reproduced; partly when one",
        ("fig8", "fig9"),
        f9,
    ),
    Finding(
        "F10a",
        "4.5, fig 10",
        '"all algorithms lose performance with increasing number of obstacles"',
        "for R, RB and NE: the maximum of the mean curve (100-episode moving mean) at 20 obstacles - at 0, "
        "bootstrap CI below 0: reproduced for all, partly for some",
        ("fig10",),
        f10a,
    ),
    Finding(
        "F10b",
        "4.5, fig 10",
        'rule-based "consistently looses performance as the environment increases in '
        'density with a fairly sharp slope"',
        "the least-squares slope of RB's final performance against "
        "obstacles 0-20 below 0 (CI) and a line fitting its means with R^2 >= 0.8: reproduced; partly when "
        "only the slope",
        ("fig10",),
        f10b,
    ),
    Finding(
        "F10c",
        "4.5, fig 10",
        'neuro-evolution "is able to relatively maintain performance, but sharply '
        'declines between 15 and 20 obstacles, even unable to locate the destination on occasion"',
        "NE's drop in maximum from 15 to 20 obstacles larger than its drop from 0 to 15 (bootstrap CI of the "
        "difference above 0) and its success rate at 20 below 1: reproduced; partly when the mean difference "
        "is above 0",
        ("fig10",),
        f10c,
    ),
    Finding(
        "F11",
        "4.5, fig 11",
        'at 20 obstacles "all navigation algorithms broke down"',
        "RB and NE at 20 obstacles below their 15-obstacle final performance (Welch CI) by more than 25% of "
        "it: reproduced for both; partly when either is below",
        ("fig10", "fig11"),
        f11,
    ),
    Finding(
        "F12a",
        "4.6, fig 12",
        'with 5% noise from the start "the learning process is dampened"',
        "NE with noise - NE without (dense) over episodes 100-900 below 0 (Welch CI) and slower to 90% of its "
        "level at 900: reproduced; partly when only below",
        ("fig8", "fig12"),
        f12a,
    ),
    Finding(
        "F12b",
        "4.6, fig 12",
        'as noise ramps from 5% to 10% over episodes 900-1100 there is "little or no '
        'effect in the performance of the neuro-evolutionary algorithm"',
        "NE's mean over episodes 1100-1300 - "
        "its mean over 700-900 (paired over runs): CI within +-10% of its 700-900 level reproduced; partly "
        "when only the mean is",
        ("fig12",),
        f12b,
    ),
    Finding(
        "F12c",
        "4.6, fig 12",
        'neuro-evolution "continues unimpeded to significantly outperform the rule-based '
        'navigation algorithm which is strongly affected by the increased noise"',
        "RB's change across the "
        "ramp (1100-1300 - 700-900) below 0 and NE - RB from episode 1100 on above 0 (CIs): reproduced; "
        "partly when one",
        ("fig12",),
        f12c,
    ),
    Finding(
        "F12d",
        "4.6, fig 12",
        "policy gradient is shown with the others",
        "PG ran on figure 12's setting and its curve is drawn",
        ("fig12",),
        f12d,
    ),
    Finding(
        "F13",
        "4.7, fig 13",
        "20 obstacles with sensor and actuator noise: learning curves of random, rule-based and neuro-evolution",
        "as F11, with noise: RB and NE at 20 obstacles with noise below "
        "their 15-obstacle level without (Welch CI): reproduced for both, partly for one",
        ("fig10", "fig13"),
        f13,
    ),
    Finding(
        "F14",
        "4.7, fig 14",
        '"the neuro-evolution algorithm is the best performer overall, able to maintain '
        "good performance until the noise level reaches 20%, at which point performance falls away "
        'significantly"',
        "at every noise level NE's maximum above the best other's (bootstrap CI), and NE's "
        "fall per point of noise beyond 20% larger than up to 20% (CI above 0): reproduced; partly when some "
        "levels or the knee hold",
        ("fig14",),
        f14,
    ),
    Finding(
        "T1a",
        "5.1, table 1",
        'rule-based "required significant tuning" of "the probabilistic '
        'distributions" and "the speed control function" on the Pioneer; after tuning "similar '
        'performance"',
        "on the Pioneer in the lab, tuned - default RB over the same 50 trials above 0 "
        "(paired CI) and tuned Pioneer within 3 of default compact: reproduced; partly when only the first",
        ("table1",),
        t1a,
    ),
    Finding(
        "T1b",
        "5.2, table 1",
        'neuro-evolution "required no tuning"; the network trained in simulation '
        '"was used directly" with "the tuned speed controller left in place"',
        "figure 8's networks, "
        "unchanged, on the Pioneer with its tuned speed map: their mean over networks within 2.0 of tuned RB "
        "or above, with a CI reaching 0: reproduced; partly when only the best network's CI reaches 0",
        ("table1",),
        t1b,
    ),
    Finding(
        "T1c",
        "5, table 1",
        "the table's numbers (starts A-E, 10 trials each)",
        "on the Pioneer, NE's best "
        "network against tuned RB ordered as in the paper at 4 or more of 5 starts, and both within a factor "
        "2 of the paper's numbers at 4 or more: reproduced; partly when the order holds at 3",
        ("table1",),
        t1c,
    ),
    Finding(
        "T1d",
        "5.2",
        '"all algorithms had similar time spent in recovering from collisions (less than 10 '
        'seconds)"; neuro-evolution "spent 9% on average less time recovering"',
        "on the Pioneer, mean "
        "collision-recovery time per episode of NE (over networks) and tuned RB both under 10 s and NE's at "
        "most RB's: reproduced; partly when one",
        ("table1",),
        t1d,
    ),
]


def judge_all(ev: Evidence) -> list[tuple[Finding, Judgement]]:
    out = []
    for f in FINDINGS:
        try:
            j = f.judge(ev)
        except NotRun as e:
            j = Judgement("not run", f"needs {e}, which has no runs")
        except (ValueError, ZeroDivisionError, KeyError) as e:
            j = Judgement("not judged", f"not measurable at this scale: {e}")
        out.append((f, j))
    return out
