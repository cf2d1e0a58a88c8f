"""The sensitivity studies' section of results.md: each finding re-judged by its own rule under each value of
the choice it may rest on (the finding's function run on the variant's runs in place of the item's)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from learners.algorithms.rule_based import RuleBasedParams, RuleBasedPolicy
from learners.analysis.reproduction import findings as fd
from learners.analysis.reproduction import paths, transfer
from learners.analysis.reproduction.cache import cached
from learners.analysis.reproduction.items import TUNED_RULE_BASED
from learners.analysis.reproduction.runs import Curves, Point, StudyRuns, best_network, load
from learners.analysis.reproduction.sensitivity import NOISE_VARIANTS
from sim.scenario import Scenario

BY_ID = {f.id: f for f in fd.FINDINGS}
PIONEER_MAPS = [
    {"full_speed_quality": 0.9, "top_speed_fraction": 1.0},
    {"full_speed_quality": 0.9, "top_speed_fraction": 0.8},
    {"full_speed_quality": 0.9, "top_speed_fraction": 0.6},
    {"full_speed_quality": 0.75, "top_speed_fraction": 0.6},
]


def _study(item: str, curves: dict[str, Curves], like: Point | None = None) -> StudyRuns:
    point = Point(0, {}, like.scenario if like else {}, curves)
    return StudyRuns(item, item, [point])


def _judge(finding: str, ev: fd.Evidence) -> str:
    try:
        j = BY_ID[finding].judge(ev)
    except fd.NotRun as e:
        return f"not run ({e})"
    except (ValueError, ZeroDivisionError, KeyError) as e:
        return f"not judged ({e})"
    return f"**{j.verdict}**: {j.measured}"


def _noise_model(noise: dict[str, Any]) -> str:
    """A noise model by its signals' gains (those it sets) and whether the odometry's noise accumulates."""
    parts = [f"{k}={noise[k]}" for k in ("sonar", "actuators", "odometry") if k in noise]
    if noise.get("odometry_accumulates") is False:
        parts.append("odometry read afresh")
    if noise.get("relative") is False:
        parts.append("absolute")
    if noise.get("distribution", "gaussian") != "gaussian":
        parts.append(noise["distribution"])
    return ", ".join(parts)


def _value(values: dict[str, Any]) -> str:
    (v,) = values.values()
    if isinstance(v, dict):  # a noise model names its signals; other changes every field they set
        return _noise_model(v) or ", ".join(f"{k}={v[k]}" for k in v)
    return str(v)


def _per_point(
    base: fd.Evidence,
    study: StudyRuns | None,
    item: str,
    findings: tuple[str, ...],
    column: str,
    title: str,
    note: str,
) -> list[str]:
    """A table row per point of a sensitivity study: each finding judged with that point's runs as `item`'s."""
    if study is None:
        return []
    md = [title, "", note, "", f"| {column} | " + " | ".join(findings) + " |", "|---" * (len(findings) + 1) + "|"]
    for p in study.points:
        ev = fd.Evidence({**base.studies, item: _study(item, p.curves, p)})
        md.append(f"| {_value(p.values)} | " + " | ".join(_judge(f, ev) for f in findings) + " |")
    return md + [""]


def _noise_sweep(base: fd.Evidence, study: StudyRuns | None, title: str, note: str) -> list[str]:
    """F14 and A1 with figure 14's sweep run under another noise model: per model, its points at 10-30% and
    figure 14's own 0% point (rule-based and neuro-evolution: the study runs no random driver)."""
    fig14 = base.studies.get("fig14")
    if study is None or fig14 is None:
        return []
    zero = fig14.point(level=0.0)
    models: dict[str, list[Point]] = {}
    for p in study.points:
        (noise,) = p.values.values()
        name = _noise_model(noise)
        models.setdefault(name, [Point(0, {"scenario.noise.level": 0.0}, zero.scenario,
                                       {k: zero.curves[k] for k in (fd.RB, fd.NE) if k in zero.curves})])  # fmt: skip
        models[name].append(Point(len(models[name]), {"scenario.noise.level": noise["level"]}, p.scenario, p.curves))
    md = [title, "", note, "", "| noise model | F14 | A1 |", "|---|---|---|"]
    for name, points in models.items():
        ev = fd.Evidence({**base.studies, "fig14": StudyRuns("fig14", "fig14", points)}, base.table1, base.paths)
        md.append(f"| {name} | {_judge('F14', ev)} | {_judge('A1', ev)} |")
    return md + [""]


def _paths_and_f8b(base: fd.Evidence, study: StudyRuns | None, out: Path, seed: int, column: str, title: str,
                   note: str) -> list[str]:  # fmt: skip
    """F8b from a dense variant's curves and F9 from its networks driven from figure 9's starts in its world."""
    if study is None:
        return []

    md = [title, "", note, "", f"| {column} | F8b | F9 |", "|---|---|---|"]
    for p in study.points:
        ev = fd.Evidence({**base.studies, "fig8": _study("fig8", p.curves, p)})
        ne = p.curves.get(fd.NE)
        nets = ne.networks if ne is not None else []
        if ne is not None and ne.n >= 2 and all(n is not None for n in nets):
            key = {"runs": ne.runs, "seed": seed, "scenario": p.scenario}
            world = Scenario.model_validate(p.scenario)
            name = f"{study.item.split('/')[-1]}-{p.index}-paths.json"
            ev.paths = cached(
                out / "sensitivity" / name, key, lambda n=nets, w=world: paths.sample_paths(n, seed, scenario=w)
            )
        md.append(f"| {_value(p.values)} | {_judge('F8b', ev)} | {_judge('F9', ev)} |")
    return md + [""]


def _variants(out: Path, base: fd.Evidence, seed: int) -> list[str]:
    md: list[str] = []
    d = out / "sensitivity"
    md += _per_point(base, load(d, "noise-model"), "fig12", ("F12b", "F12c"), "signals",
                     "### Noise model (F12b, F12c): which signals carry figure 12's noise",
                     "The default (every signal) is figure 12 above.")  # fmt: skip
    md += _per_point(base, load(d, "fence-gap"), "fig7", ("F7a", "F7b", "F7c"), "gap m",
                     "### The fence's gap width (F7a, F7b, F7c)", "0.5 m (the default) is figure 7 above.")  # fmt: skip
    md += _noise_sweep(base, load(d, "noise-model-sweep"),
                       "### Noise model on figure 14's sweep (F14, A1): which signals carry the noise",
                       "Figure 14 (every signal) is above. Each row is the sweep at 10%, 20% and 30% with the noise "
                       "on some signals only, and figure 14's own 0% point; the best other learner is rule-based "
                       "(no random driver).")  # fmt: skip
    for v in NOISE_VARIANTS:
        md += _per_point(base, load(d, v.name), "fig12", ("F12b", "F12c"), "noise model",
                         f"### {v.choice.capitalize()} (F12b, F12c): figure 12's schedule",
                         v.note + " Figure 12 above is the default.")  # fmt: skip
        md += _noise_sweep(base, load(d, f"{v.name}-sweep"),
                           f"### {v.choice.capitalize()}, on figure 14's sweep (F14, A1)",
                           f"{v.note} Every signal carries the noise, as in figure 14; the sweep at "
                           "10%, 20% and 30% and figure 14's own 0% point (without noise the models agree); the "
                           "best other learner is rule-based (no random driver).")  # fmt: skip
    md += _paths_and_f8b(base, load(d, "objective-weights"), out, seed, "objective weights",
                         "### The objective's weights (F8b, F9): the weight of a second in collision recovery",
                         "gamma 1 (the default) is figures 8 and 9 above. F8b's second part (rule-based on dense "
                         "below no-obstacles) still reads figure 6 under the default weights.")  # fmt: skip
    md += _paths_and_f8b(base, load(d, "sonar-cone"), out, seed, "cone",
                         "### The sonar cone (F8b, F9): each sonar's full opening, degrees",
                         "45 degrees (the default on compact: no gaps between the 8 cones) is figures 8 and 9 "
                         "above; figure 9's starts are driven in the variant's own world.")  # fmt: skip
    ne = load(d, "neuroevolution-settings")
    if ne is not None:
        p = ne.only
        rb = p.curves["rule-based"]
        md += ["### Neuro-evolution's settings (F8b), on dense beside the default rule-based navigator", "",
               "The default network (mutation scale 0.01, epsilon 0.1, 10 hidden units, parent credit) is figure 8.",
               "", "| variant | F8b |", "|---|---|"]  # fmt: skip
        for label, c in p.curves.items():
            if label == "rule-based":
                continue
            ev = fd.Evidence({**base.studies, "fig8": _study("fig8", {"rule-based": rb, "neuroevolution": c}, p)})
            md.append(f"| {label} | {_judge('F8b', ev)} |")
        md.append("")
    rb_study = load(d, "rule-based-settings")
    fig8 = base.studies.get("fig8")
    if rb_study is not None and fig8 is not None:
        p = rb_study.only
        ne_default = fig8.only.curves["neuroevolution"]
        md += ["### The rule-based navigator's settings (F8b): figure 8's networks against other navigators", "",
               "| navigator | F8b |", "|---|---|"]  # fmt: skip
        for label, c in p.curves.items():
            ev = fd.Evidence({**base.studies, "fig8": _study("fig8", {"rule-based": c, "neuroevolution": ne_default},
                                                             p)})  # fmt: skip
            md.append(f"| {label} | {_judge('F8b', ev)} |")
        md.append("")
    return md


def _speed_maps(base: fd.Evidence, out: Path, seed: int) -> list[str]:
    """T1b and T1d under other Pioneer speed maps: figure 8's networks and the tuned navigator, no training."""
    fig8 = base.studies.get("fig8")
    ne = fig8.only.curves.get("neuroevolution") if fig8 else None
    if ne is None or ne.n < 2 or base.table1 is None:
        return []

    best_net = best_network(ne)

    def compute() -> list[dict[str, Any]]:
        rows = []
        for speed_map in PIONEER_MAPS:
            rb = transfer.trials(lambda: RuleBasedPolicy(RuleBasedParams(**TUNED_RULE_BASED)),
                                 transfer.Condition("rule-based", "pioneer-3dx", speed_map), seed)  # fmt: skip
            cond = transfer.Condition("neuroevolution", "pioneer-3dx", speed_map)
            nets = [transfer.trials(lambda n=n: transfer.network_policy(n), cond, seed) for n in ne.networks]
            rows.append({"speed_map": speed_map, "rule": rb, "networks": nets})
        return rows

    rows = cached(out / "sensitivity" / "pioneer-speed-map.json", {"runs": ne.runs, "seed": seed}, compute)
    md = ["### The Pioneer's speed map (T1a-T1d): figure 8's networks and the tuned navigator under four maps", "",
          "T1a compares the tuned navigator under each map with the default navigator under the untuned map, as "
          "table 1 does; the best network is the main table's (the best in training), driven under each map.", "",
          "| full speed from quality | top speed fraction | T1a | T1b | T1c | T1d |",
          "|---|---|---|---|---|---|"]  # fmt: skip
    for row in rows:
        t = dict(base.table1)
        t["rule-based, tuned, pioneer-3dx"] = {"trials": row["rule"]}
        t["neuro-evolution, every network, pioneer-3dx"] = {"networks": row["networks"]}
        t["neuro-evolution, best network, pioneer-3dx"] = {"trials": row["networks"][best_net]}
        ev = fd.Evidence(base.studies, table1=t)
        sm = row["speed_map"]
        md.append(f"| {sm['full_speed_quality']} | {sm['top_speed_fraction']} | "
                  + " | ".join(_judge(f, ev) for f in ("T1a", "T1b", "T1c", "T1d")) + " |")  # fmt: skip
    return md + [""]


def sensitivity_markdown(out: Path, base: fd.Evidence, seed: int) -> list[str]:
    body = _variants(out, base, seed) + _speed_maps(base, out, seed)
    if not body:
        return []
    head = ["## Sensitivity: the choices the findings may rest on", "",
            "Each study varies one choice the paper does not make (learners/analysis/reproduction/sensitivity.py); "
            "each row re-judges the finding by its own rule on that study's runs.", ""]  # fmt: skip
    return head + body
