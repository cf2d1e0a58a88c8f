"""DIR/results.md, DIR/results.json and DIR/figures/ from whatever the reproduction directory holds.

Written after training and again on every call, so a report of a reproduction still training says what it
rests on (runs per item) and marks what has not run. Table 1 and figure 9 drive figure 8's networks without
learning; their numbers are kept in DIR/table1.json and DIR/fig9.json and recomputed only when the networks
they read change.
"""

from __future__ import annotations

import json
import math
import subprocess
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from learners.algorithms.version import evonav_version
from learners.analysis.reproduction import figures, paths, transfer
from learners.analysis.reproduction import measures as m
from learners.analysis.reproduction.cache import cached
from learners.analysis.reproduction.findings import PAPER_TABLE1, VERDICTS, Evidence, judge_all
from learners.analysis.reproduction.items import DENSITIES, ITEMS, NOISE_LEVELS, RAMP, TUNED_RULE_BASED
from learners.analysis.reproduction.runs import StudyRuns, best_network, load
from learners.analysis.statistics import over_runs, t_interval

CURVE_FIGURES = {  # item -> (the study it reads, its point, title)
    "fig6": ("fig6", {}, "figure 6: no obstacles"),
    "fig7": ("fig7", {}, "figure 7: fence"),
    "fig8": ("fig8", {}, "figure 8: dense (15 obstacles)"),
    "fig11": ("fig10", {"obstacles": 20}, "figure 11: 20 obstacles"),
    "fig12": ("fig12", {}, "figure 12: dense with noise, 5% ramped to 10% over episodes 900-1100"),
    "fig13": ("fig13", {"obstacles": 20}, "figure 13: 20 obstacles with noise (5% ramped to 10%)"),
}
RAMPED = {"fig12", "fig13"}


def evidence(out: Path, seed: int) -> Evidence:
    studies = {name: load(out, name) for name, item in ITEMS.items() if item.body is not None}
    ev = Evidence(studies)
    fig8 = studies.get("fig8")
    ne = fig8.only.curves.get("neuroevolution") if fig8 else None
    if ne is not None and ne.n >= 2 and all(n is not None for n in ne.networks):
        key = {"runs": ne.runs, "seed": seed, "tuned": TUNED_RULE_BASED}
        best = best_network(ne)
        ev.table1 = cached(out / "table1.json", key, lambda: transfer.table1(ne.networks, best, TUNED_RULE_BASED, seed))

        def fig9() -> dict[str, Any]:
            drawn = paths.drawn(ne.networks, best, seed)
            return {**paths.sample_paths(ne.networks, seed), "drawn": drawn, "best": best}

        ev.paths = cached(out / "fig9.json", key, fig9)
    return ev


def draw(ev: Evidence, out: Path) -> list[str]:
    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    made: list[Path] = []
    for name, (study, point, title) in CURVE_FIGURES.items():
        s = ev.studies.get(study)
        if s is None:
            continue
        p = s.point(**point) if point else s.only
        ramp = (RAMP["ramp_start"], RAMP["ramp_end"]) if name in RAMPED else None
        made += figures.learning_curves(p, title, fig_dir / name, ramp)
    if (s := ev.studies.get("fig10")) is not None:
        made += figures.against_setting(s.points, list(DENSITIES), "obstacles",
                                        "figure 10: the impact of obstacle density", fig_dir / "fig10")  # fmt: skip
    if (s := ev.studies.get("fig14")) is not None:
        made += figures.against_setting(s.points, [100 * lv for lv in NOISE_LEVELS], "noise level (%)",
                                        "figure 14: the impact of signal noise (dense)", fig_dir / "fig14")  # fmt: skip
    if ev.paths is not None and (s := ev.studies.get("fig8")) is not None:
        made += figures.sample_paths(s.only.scenario, ev.paths["drawn"], fig_dir / "fig9", 0.1)
    if ev.table1 is not None:
        made += figures.table1(table1_rows(ev.table1), _paper_rows(), fig_dir / "table1")
    return sorted(p.name for p in made if p.suffix == ".png")


def _paper_rows() -> dict[str, list]:
    return {"rule-based, real": PAPER_TABLE1["rule-based, real"], "neuro-evolution, real": PAPER_TABLE1[
        "neuro-evolution, real"]}  # fmt: skip


def _mean_sd(trials: list[float]) -> tuple[float, float]:
    """The mean and the sample sd (NaN with one trial) of a start's trials: learners/analysis/statistics.py's rule."""
    s = over_runs(trials)
    assert s.mean is not None, "a start of table 1 has trials"
    return s.mean, math.nan if s.sd is None else s.sd


def table1_rows(t: dict[str, Any]) -> dict[str, dict[str, tuple[float, float]]]:
    rows = {}
    for name, row in t.items():
        if "trials" in row:
            rows[name] = {s: _mean_sd([x[0] for x in v]) for s, v in row["trials"].items()}
    return rows


# -- results.md ------------------------------------------------------------------------------------------------


def _learner_table(s: StudyRuns) -> list[str]:
    lines = ["| point | learner | runs | final performance (last 10%), mean [95% CI] | maximum achieved [95% CI] | "
             "success rate | collision s |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    for p in s.points:
        values = ", ".join(f"{k.split('.')[-1]}={v}" for k, v in p.values.items())
        for label, c in p.curves.items():
            if c.n < 2:
                lines.append(f"| {values} | {label} | {c.n} of {c.planned} | - | - | - | - |")
                continue
            fin, peak = t_interval(m.final(c)), m.max_achieved(c)
            succ, coll = t_interval(m.final(c, "success_rate")), t_interval(m.final(c, "collision_time_s"))
            lines.append(f"| {values} | {label} | {c.n} of {c.planned} | {fin.text()} | {peak.text()} | "
                         f"{succ.value:.0%} | {coll.value:.1f} |")  # fmt: skip
    return lines


def _table1_md(t: dict[str, Any]) -> list[str]:
    starts = sorted(next(v for v in t.values() if "trials" in v)["trials"])
    head = "| row | " + " | ".join(starts) + " | recovery s |"
    lines = [head, "|---" * (len(starts) + 2) + "|"]
    for name, row in t.items():
        if "trials" in row:
            cells = ["{:.1f} +- {:.1f}".format(*_mean_sd([x[0] for x in row["trials"][s]])) for s in starts]
            rec = np.mean([x[1] for s in starts for x in row["trials"][s]])
        else:
            nets = row["networks"]
            cells = []
            for s in starts:
                iv = t_interval([float(np.mean([x[0] for x in net[s]])) for net in nets])
                cells.append(f"{iv.value:.1f} [{iv.low:.1f}, {iv.high:.1f}]")
            rec = np.mean([x[1] for net in nets for s in starts for x in net[s]])
            name = f"{name} ({len(nets)} networks: mean [95% CI] over networks)"
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {rec:.1f} |")
    for name, values in PAPER_TABLE1.items():
        lines.append(f"| paper: {name} | " + " | ".join(f"{a} +- {b}" for a, b in values) + " | |")
    return lines


def _git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              cwd=Path(__file__).parent, timeout=10).stdout.strip() or "unknown"  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def write_report(out: Path, names: list[str], meta: dict[str, Any]) -> dict[str, Any]:
    started = time.perf_counter()
    timing_file = out / "timing.json"
    timing = json.loads(timing_file.read_text()) if timing_file.exists() else {"training_s": 0.0, "calls": 0}
    if meta.get("trained_this_call"):
        timing["training_s"] += meta.get("training_s_this_call", 0.0)
        timing["calls"] += 1
    timing_file.write_text(json.dumps(timing))
    ev = evidence(out, meta.get("seed", 0))
    pngs = draw(ev, out)
    judged = judge_all(ev)
    verdicts = Counter(j.verdict for _, j in judged)
    runs_per_item = {
        name: {label: c.n for p in s.points for label, c in p.curves.items()} for name, s in ev.studies.items() if s
    }
    command = (f"evonav reproduce --runs {meta.get('runs')} --episodes {meta.get('episodes')} --workers "
               f"{meta.get('workers')} --seed {meta.get('seed')} --out DIR")  # fmt: skip
    if meta.get("item_runs"):
        command = command.replace(" --episodes", " --item-runs " + ",".join(
            f"{k}={v}" for k, v in meta["item_runs"].items()) + " --episodes")  # fmt: skip
    md = ["# The paper reproduced: every figure, table 1, and every finding judged", "",
          f"Made by `{command}` (evonav {evonav_version()}, commit {_git_commit()}); training took "
          f"{timing['training_s'] / 60:.0f} min of wall time over {timing['calls']} call(s) on this machine. "
          "Runs per learner and point, by item: " + "; ".join(
              f"{k} {', '.join(f'{le} {n}' for le, n in v.items())}" for k, v in runs_per_item.items()) + ".", "",
          "Each finding was judged by the rule beside it, written before the numbers (learners/analysis/reproduction/"
          "findings.py). Intervals are 95%: Student's t over runs for one learner, Welch's for a difference, the "
          "bootstrap over runs for statistics of mean curves.", "",
          "## Findings", "", "| id | where | the paper | rule | measured | verdict |",
          "|---|---|---|---|---|---|"]  # fmt: skip
    for f, j in judged:
        md.append(f"| {f.id} | {f.where} | {f.claim} | {f.rule} | {j.measured} | **{j.verdict}** |")
    md += ["", "Verdicts: " + ", ".join(f"{verdicts[v]} {v}" for v in VERDICTS if verdicts[v]), ""]
    for name in ("fig6", "fig7", "fig8", "fig9", "fig10", "fig11", "fig12", "fig13", "fig14", "table1"):
        item = ITEMS[name]
        md += [f"## {name}: {item.title}", ""]
        if f"{name}.png" in pngs:
            md += [f"![{name}](figures/{name}.png)", ""]
        s = ev.studies.get(name) if item.body is not None else None
        if s is not None:
            md += _learner_table(s) + [""]
        elif item.body is not None:
            md += ["Not run yet.", ""]
        if name == "table1" and ev.table1 is not None:
            tuned = json.dumps(TUNED_RULE_BASED)
            md += ["Objective mean +- sample sd over 10 trials per start (random heading); \"compact\" is the paper's "
                   f"\"sim\", \"pioneer-3dx\" its \"real\". Tuned rule-based parameters: `{tuned}`; the Pioneer's "
                   "tuned speed map is its platform's (sim/platform.py). The best network is the one with the best "
                   "final performance in figure 8's training.", ""] + _table1_md(ev.table1) + [""]  # fmt: skip
        if name == "fig9" and ev.paths is not None:
            md += [f"Rule-based and the best network (figure 8's run {ev.paths['best']}) from the same three "
                   "starts; F9 above compares every network with the rule-based navigator from 20 starts.",
                   ""]  # fmt: skip
    from learners.analysis.reproduction.sensitivity_report import sensitivity_markdown

    md += sensitivity_markdown(out, ev, meta.get("seed", 0))
    (out / "results.md").write_text("\n".join(md) + "\n")
    results = {
        "command": command, "version": evonav_version(), "commit": _git_commit(), "meta": meta, "timing": timing,
        "runs": runs_per_item, "verdicts": dict(verdicts), "figures": pngs,
        "findings": [{"id": f.id, "where": f.where, "claim": f.claim, "rule": f.rule, "verdict": j.verdict,
                      "measured": j.measured, "numbers": j.numbers} for f, j in judged],
        "report_s": round(time.perf_counter() - started, 1),
    }  # fmt: skip
    (out / "results.json").write_text(json.dumps(results, indent=1, default=float) + "\n")
    return results
