"""Transfer against learning from scratch: what training first in a source world saves in the target world.

The follow-up of the paper (Tumer & Knudson, "Efficient State Spaces and Policy Transfer for Robot Navigation")
evolves policies in a simple world and carries them on in a harder one, and compares that with evolving in the
hard world from the start. The two sides here, at equal episodes in the target world:

- *staged*: the run's episodes of its last stage (the target world), counted from that stage's first episode;
- *from scratch*: the same learner, seed and target world from episode 0 (it may train longer than the staged
  run's target stage; its first `T` episodes are what the staged run's `T` target episodes are compared with).

Reported, each with its 95% confidence interval over runs (learners/analysis/statistics.py: Student's t; differences by
Welch):

- the initial performance in the target world (the first window of its episodes there, as many episodes as
  the final one: what the staged learner brings, the "jumpstart" of the transfer literature), staged and from
  scratch, and their difference;
- final performance in the target world: the mean objective of the last 10% of the `T` target episodes
  (learners/analysis/statistics.py's final window), staged and from scratch (at its episode `T`, and at its own end if
  it trains longer), their difference, and the difference relative to the from-scratch value;
- episodes to reach a threshold in the target world. The objective is a cost (equation 1: 0 is a perfect
  episode, values are negative), so "90% of the from-scratch final performance" would be a level above where
  learning from scratch ends. The threshold is instead 90% of the way from where learning from scratch starts
  (its mean over the first 10% of episodes) to where it ends (its final performance at `T`): the paper's own
  sense of converging (and figure 8's finding in docs/results.md). A run has reached it at the first episode its
  trailing mean over the final window (10% of `T`) is at or above it; a run that never does counts as needing
  all `T` episodes (so its mean is a lower bound, and `reached` says how many runs did);
- the saving: episodes to the threshold from scratch minus staged, counting only the target stage, and counting
  the source stage's episodes too (the honest total); and the same in compute: the robot time simulated until
  the threshold (the sum of the episodes' durations, which is what the simulator's work is proportional to;
  the source stage's time included), and wall-clock seconds where the runs' own wall time is known;
- the curves, aligned at the start of the target stage (episode 0 of both sides is the first in the target).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from learners.analysis import statistics
from learners.analysis.statistics import final_means, final_window, first_mean

DEFAULT_THRESHOLD = 0.9


@dataclass(frozen=True)
class Side:
    """One side's runs: objectives and episode durations (runs x episodes, NaN where not stored) in the target
    world from its first episode there; `before_s`: per run, the robot time simulated before it (the source
    stages; 0 from scratch) and `before_episodes` their count; `wall_per_sim_s`: per run, wall seconds per
    simulated second where known (NaN otherwise)."""

    objective: np.ndarray
    time_s: np.ndarray
    before_episodes: int = 0
    before_s: np.ndarray | None = None
    wall_per_sim_s: np.ndarray | None = None

    @property
    def runs(self) -> int:
        return int(self.objective.shape[0])


def _start_level(m: np.ndarray, upto: int) -> float | None:
    w = final_window(upto)
    head = m[:, :w]
    return float(np.nanmean(head)) if np.isfinite(head).any() else None


def episodes_to(m: np.ndarray, level: float, upto: int) -> tuple[list[float], list[bool]]:
    """Per run, the episodes (counted from the target stage's start) until its trailing mean over the final
    window first reaches `level`; `upto` where it never does (and False in the second list)."""
    w = final_window(upto)
    smooth = statistics.moving_average(m[:, :upto], w)
    episodes, reached = [], []
    for row in smooth:
        hits = np.flatnonzero(row[w - 1 :] >= level)
        if hits.size:
            episodes.append(float(hits[0] + w))  # episodes driven, the hit's own included
            reached.append(True)
        else:
            episodes.append(float(upto))
            reached.append(False)
    return episodes, reached


def _sim_seconds(side: Side, episodes: list[float]) -> list[float | None]:
    out: list[float | None] = []
    before = np.zeros(side.runs) if side.before_s is None else side.before_s
    for i, k in enumerate(episodes):
        t = side.time_s[i, : int(k)]
        out.append(float(before[i] + np.nansum(t)) if np.isfinite(t).any() else None)
    return out


def _wall(side: Side, sim_s: list[float | None]) -> list[float | None]:
    if side.wall_per_sim_s is None:
        return [None] * side.runs
    return [
        None if s is None or not np.isfinite(r) else float(s * r)
        for s, r in zip(sim_s, side.wall_per_sim_s, strict=True)
    ]


def _summary(values: list[float | None]) -> dict[str, Any]:
    return statistics.over_runs(values).as_dict()


def _saving(scratch: list[float | None], staged: list[float | None]) -> dict[str, Any]:
    a, b = statistics.over_runs(scratch), statistics.over_runs(staged)
    d = statistics.welch(a, b).as_dict()
    d["fraction"] = None if not a.mean or b.mean is None else 1.0 - b.mean / a.mean
    # A saving whose interval is wider on each side than the saving itself does not even say its sign: it is
    # reported as no saving shown, not as a number (nor as a percentage).
    low, high, diff = d.get("ci95_low"), d.get("ci95_high"), d.get("difference")
    d["meaningful"] = low is not None and high is not None and diff is not None and (high - low) / 2 <= abs(diff)
    return d


def _curve(m: np.ndarray, window: int, points: int) -> dict[str, Any]:
    smooth = statistics.moving_average(m, window)
    n = smooth.shape[1]
    edges = np.unique(np.linspace(0, n, min(points, n) + 1).astype(int)) if n else np.array([0])
    episode, mean, ci = [], [], []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        per_run = np.nanmean(smooth[:, a:b], axis=1) if np.isfinite(smooth[:, a:b]).any() else np.full(1, np.nan)
        s = statistics.over_runs(per_run.tolist())
        episode.append(int(a))
        mean.append(s.mean)
        ci.append(None if s.ci95_high is None or s.mean is None else s.ci95_high - s.mean)
    return {"episode": episode, "mean": mean, "ci95": ci}


def compare(staged: Side, scratch: Side, threshold: float = DEFAULT_THRESHOLD, points: int = 100) -> dict[str, Any]:
    """The report of the module's docstring, as plain JSON-ready values."""
    if not 0 < threshold <= 1:
        raise ValueError(f"threshold {threshold}: a fraction of the way to the from-scratch final, in (0, 1]")
    t = int(staged.objective.shape[1])
    t_scratch = int(scratch.objective.shape[1])
    if t < 1 or t_scratch < t:
        raise ValueError(f"from scratch trains {t_scratch} episodes, fewer than the target stage's {t}")
    staged_final = final_means(staged.objective, t)
    scratch_final = final_means(scratch.objective, t)
    a, b = statistics.over_runs(staged_final), statistics.over_runs(scratch_final)
    difference = statistics.welch(a, b).as_dict()
    difference["relative"] = None if not b.mean or a.mean is None else (a.mean - b.mean) / abs(b.mean)
    final = {
        "staged": a.as_dict(),
        "scratch": b.as_dict(),
        "difference": difference,
        "scratch_at_its_end": _summary(final_means(scratch.objective, t_scratch)) if t_scratch > t else None,
    }
    # Where each side starts in the target world (transfer's "jumpstart"): the mean of its first window there.
    head = [first_mean(r[:t]) for m in (staged, scratch) for r in m.objective]
    i0, i1 = statistics.over_runs(head[: staged.runs]), statistics.over_runs(head[staged.runs :])
    initial = {"staged": i0.as_dict(), "scratch": i1.as_dict(), "difference": statistics.welch(i0, i1).as_dict()}
    start, end = _start_level(scratch.objective, t), b.mean
    report: dict[str, Any] = {
        "target_episodes": t,
        "scratch_episodes": t_scratch,
        "source_episodes": staged.before_episodes,
        "final_window": final_window(t),
        "final_performance": final,
        "initial_performance": initial,
        "threshold": {"fraction": threshold, "scratch_start": start, "scratch_final": end, "level": None},
        "episodes_to_threshold": None,
        "compute_to_threshold": None,
        "curves": {
            "window": final_window(t),
            "staged": _curve(staged.objective, final_window(t), points),
            "scratch": _curve(scratch.objective, final_window(t), points),
        },
    }
    report["warnings"] = [
        w
        for what, n in (("staged", a.n), ("from scratch", b.n))
        if (w := statistics.small_sample_warning(f"{what} in the target world", n))
    ]
    if t_scratch > t and b.mean is not None and final["scratch_at_its_end"]["mean"] is not None:
        report["warnings"].append(
            f"from scratch: its final performance here ({b.mean:.2f}) is at episode {t} of the target world, "
            f"level with the staged side; the study's results give it at its own end, episode {t_scratch} "
            f"({final['scratch_at_its_end']['mean']:.2f})"
        )
    if start is None or end is None:
        return report  # nothing stored yet on one side: no level to reach
    level = start + threshold * (end - start)
    report["threshold"]["level"] = level
    # The threshold is a level between where learning from scratch starts and where it ends: if learning is not
    # shown (its final not above its start, by Welch's interval), that level marks no progress and the episodes
    # to it measure nothing (a learner that does not learn crosses it by noise).
    learning = statistics.welch(b, i1).as_dict()
    report["threshold"]["learning"] = learning
    report["threshold"]["meaningful"] = learning.get("ci95_low") is not None and learning["ci95_low"] > 0
    if not report["threshold"]["meaningful"]:
        report["warnings"].append(
            "episodes to the threshold: learning from scratch is not shown in the target world (final - initial "
            f"{_ci(learning)}), so a level between its start and its end marks no progress and the episodes to "
            "it mean nothing"
        )
    staged_k, staged_hit = episodes_to(staged.objective, level, t)
    scratch_k, scratch_hit = episodes_to(scratch.objective, level, t)
    with_source = [k + staged.before_episodes for k in staged_k]
    report["episodes_to_threshold"] = {
        "staged": {**_summary(staged_k), "reached": int(sum(staged_hit))},
        "scratch": {**_summary(scratch_k), "reached": int(sum(scratch_hit))},
        "saving": _saving(scratch_k, staged_k),
        "saving_with_source": _saving(scratch_k, with_source),
    }
    staged_sim, scratch_sim = _sim_seconds(staged, staged_k), _sim_seconds(scratch, scratch_k)
    staged_wall, scratch_wall = _wall(staged, staged_sim), _wall(scratch, scratch_sim)
    report["compute_to_threshold"] = {
        "simulated_s": {"staged": _summary(staged_sim), "scratch": _summary(scratch_sim),
                        "saving": _saving(scratch_sim, staged_sim)},
        "wall_s": {"staged": _summary(staged_wall), "scratch": _summary(scratch_wall),
                   "saving": _saving(scratch_wall, staged_wall)},
    }  # fmt: skip
    return report


def _ci(d: dict[str, Any] | None, fmt: str = "{:.2f}") -> str:
    if d is None or d.get("mean", d.get("difference")) is None:
        return "n/a"
    value = d.get("mean", d.get("difference"))
    if d.get("ci95_low") is None:
        return fmt.format(value)
    return f"{fmt.format(value)} [{fmt.format(d['ci95_low'])}, {fmt.format(d['ci95_high'])}]"


def describe(report: dict[str, Any]) -> list[str]:
    """The report as lines of text (the command line prints them; docs/transfer.md quotes them)."""
    f = report["final_performance"]
    lines = [
        f"target world: {report['target_episodes']} episodes staged (after {report['source_episodes']} in the "
        f"source) vs the first {report['target_episodes']} of {report['scratch_episodes']} from scratch; "
        f"final window {report['final_window']} episodes",
        f"final performance, staged:        {_ci(f['staged'])}",
        f"final performance, from scratch:  {_ci(f['scratch'])}",
        f"staged - from scratch:            {_ci(f['difference'])}"
        + ("" if f["difference"]["relative"] is None else f" ({100 * f['difference']['relative']:+.1f}%)"),
    ]
    i = report["initial_performance"]
    lines.append(f"initial performance (first {report['final_window']} target episodes), staged {_ci(i['staged'])} "
                 f"vs from scratch {_ci(i['scratch'])}: {_ci(i['difference'])}")  # fmt: skip
    if f["scratch_at_its_end"] is not None:
        lines.append(f"from scratch at its end ({report['scratch_episodes']}): {_ci(f['scratch_at_its_end'])}")
    th, e, c = report["threshold"], report["episodes_to_threshold"], report["compute_to_threshold"]
    if e is None or c is None:
        return [*lines, "episodes to threshold: not known (a side has no stored episodes)"]
    n = f["staged"]["n"]

    if not th.get("meaningful", True):
        return [*lines, f"episodes to threshold: not meaningful: learning from scratch is not shown in the target "
                        f"world (final - initial {_ci(th['learning'])})"]  # fmt: skip

    def pct(d: dict[str, Any]) -> str:
        if not d.get("meaningful", True):
            return " (no saving shown: its interval is wider than the saving on each side)"
        if d["fraction"] is None:
            return ""
        return f" ({100 * d['fraction']:.0f}% less)" if d["fraction"] >= 0 else f" ({-100 * d['fraction']:.0f}% more)"

    lines += [
        f"threshold: {th['fraction']:.0%} of the way from scratch's start ({th['scratch_start']:.2f}) to its final "
        f"({th['scratch_final']:.2f}) = {th['level']:.2f}",
        f"episodes to threshold, staged:       {_ci(e['staged'], '{:.0f}')} (reached {e['staged']['reached']}/{n})",
        f"episodes to threshold, from scratch: {_ci(e['scratch'], '{:.0f}')} (reached {e['scratch']['reached']}/"
        f"{f['scratch']['n']})",
        f"saving, target episodes only:        {_ci(e['saving'], '{:.0f}')}{pct(e['saving'])}",
        f"saving, source episodes counted:     {_ci(e['saving_with_source'], '{:.0f}')}{pct(e['saving_with_source'])}",
        f"simulated robot time to threshold (source included), staged {_ci(c['simulated_s']['staged'], '{:.0f}')} s"
        f" vs from scratch {_ci(c['simulated_s']['scratch'], '{:.0f}')} s; saving "
        f"{_ci(c['simulated_s']['saving'], '{:.0f}')} s{pct(c['simulated_s']['saving'])}",
        f"wall-clock to threshold (source included), staged {_ci(c['wall_s']['staged'])} s vs from scratch "
        f"{_ci(c['wall_s']['scratch'])} s{pct(c['wall_s']['saving'])}",
    ]
    return lines
