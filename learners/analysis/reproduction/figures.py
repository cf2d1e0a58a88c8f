"""The reproduction's figures in the style of the paper's: the same axes and learners, 40-run means with bands.

- learning curves (figures 6, 7, 8, 11, 12, 13): the objective against the episode, the mean over runs of a
  50-episode moving mean, with its 95% confidence band over runs (learners/analysis/statistics.py: Student's t per
  episode);
- maxima against a setting (figures 10, 14): "maximum system objective achieved" (measures.max_achieved) per
  learner with bootstrap 95% error bars, and beside it the final performance (last 10%) with t intervals;
- figure 9: sample paths of the rule-based navigator and the best network from the same starts in `dense`, with
  a star every second as the paper plots them;
- table 1: the per-start means of every row, with the paper's numbers beside them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from learners.analysis.figure_files import pyplot, save
from learners.analysis.palette import learner_colour
from learners.analysis.reproduction import measures as m
from learners.analysis.reproduction.runs import Point
from learners.analysis.statistics import moving_average, per_episode, t_interval

NAMES = {"random": "random", "rule-based": "rule-based", "neuroevolution": "neuro-evolution",
         "policy-gradient": "policy gradient"}  # fmt: skip
CURVE_WINDOW = 50


def learning_curves(point: Point, title: str, stem: Path, ramp: tuple[int, int] | None = None) -> list[Path]:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 4.2), dpi=110)
    for label, c in point.curves.items():
        if c.n == 0:
            continue
        w = min(CURVE_WINDOW, c.episodes)
        band = per_episode(moving_average(c.arrays["objective"], w))
        x = np.arange(1, c.episodes + 1)
        colour = learner_colour(c.kind)
        ax.plot(x, band.mean, color=colour, lw=1.5, label=f"{NAMES.get(c.kind, label)} ({c.n} runs)")
        if c.n >= 2:
            ax.fill_between(x, band.mean - band.ci95, band.mean + band.ci95, color=colour, alpha=0.2, lw=0)
    if ramp is not None:
        ax.axvspan(*ramp, color="#999999", alpha=0.15, lw=0, label="noise ramp 5% to 10%")
    ax.set_xlabel("episode")
    ax.set_ylabel("system objective (equation 1)")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    return save(fig, stem)


def against_setting(points: list[Point], xs: list[float], xlabel: str, title: str, stem: Path) -> list[Path]:
    plt = pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(10.0, 4.0), dpi=110)
    labels = list(dict.fromkeys(label for p in points for label in p.curves))
    for k, label in enumerate(labels):
        peaks, finals, px, fx = [], [], [], []
        kind = next(p.curves[label].kind for p in points if label in p.curves)
        for x, p in zip(xs, points, strict=True):
            c = p.curves.get(label)
            if c is None or c.n < 2:
                continue
            peaks.append(m.max_achieved(c))
            finals.append(t_interval(m.final(c)))
            px.append(x)
            fx.append(x)
        colour, offset = learner_colour(kind), (k - (len(labels) - 1) / 2) * 0.006 * (max(xs) - min(xs) or 1)
        for ax, ivs, xx in ((left, peaks, px), (right, finals, fx)):
            if not ivs:
                continue
            v = np.array([i.value for i in ivs])
            # A percentile bootstrap interval of a maximum need not contain the estimate (the maximum of a mean
            # curve is biased upwards, its resamples' more so): the bar then starts at the estimate.
            err = np.array([[max(0.0, i.value - i.low) for i in ivs], [max(0.0, i.high - i.value) for i in ivs]])
            ax.errorbar(np.array(xx) + offset, v, yerr=err, color=colour, marker="o", ms=4, capsize=3, lw=1.3,
                        label=f"{NAMES.get(kind, label)} ({ivs[0].n} runs)")  # fmt: skip
    left.set_title("maximum system objective achieved", fontsize=10)
    right.set_title("final performance (last 10% of episodes)", fontsize=10)
    for ax in (left, right):
        ax.set_xlabel(xlabel)
        ax.set_xticks(xs)
        ax.grid(alpha=0.3)
    left.set_ylabel("system objective")
    left.legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save(fig, stem)


def sample_paths(scenario: dict[str, Any], paths: dict[str, list], stem: Path, dt: float) -> list[Path]:
    plt = pyplot()
    from matplotlib.patches import Circle, Rectangle

    fig, axes = plt.subplots(1, 2, figsize=(9.0, 4.6), dpi=110)
    w, h = scenario["arena"]["width_m"], scenario["arena"]["height_m"]
    every = max(1, round(1.0 / dt))  # a star every second of the episode
    for ax, (label, runs) in zip(axes, paths.items(), strict=True):
        for ob in scenario["obstacles"]:
            if ob["shape"] == "circle":
                ax.add_patch(Circle((ob["x"], ob["y"]), ob["radius_m"], color="#555555"))
            else:
                s = ob["side_m"]
                ax.add_patch(Rectangle((ob["x"] - s / 2, ob["y"] - s / 2), s, s, color="#555555"))
        d = scenario["destination"]
        ax.add_patch(Circle((d["x"], d["y"]), scenario["goal_radius_m"], fill=False, color="#2ca02c", lw=1.5))
        for xy in runs:
            xy = np.asarray(xy)
            ax.plot(xy[:, 0], xy[:, 1], color=learner_colour(label), lw=1.2)
            ax.plot(xy[::every, 0], xy[::every, 1], "k*", ms=3)
        ax.set_xlim(0, w)
        ax.set_ylim(0, h)
        ax.set_aspect("equal")
        ax.set_title(f"{NAMES.get(label, label)}: converged policy", fontsize=10)
    fig.suptitle("figure 9: sample paths in dense (a star every second)", fontsize=10)
    fig.tight_layout()
    return save(fig, stem)


def table1(rows: dict[str, dict[str, tuple[float, float]]], paper: dict[str, list], stem: Path) -> list[Path]:
    """rows: name -> start -> (mean, sd) of the objective; paper: the paper's rows, (mean, sd) per start."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9.5, 4.2), dpi=110)
    names = list(rows) + [f"paper: {k}" for k in paper]
    starts = sorted(next(iter(rows.values())))
    width = 0.8 / len(names)
    cmap = plt.get_cmap("tab20")
    for k, name in enumerate(names):
        values = [rows[name][s] for s in starts] if name in rows else paper[name.removeprefix("paper: ")]
        x = np.arange(len(starts)) + (k - (len(names) - 1) / 2) * width
        ax.bar(x, [v[0] for v in values], width, yerr=[v[1] for v in values], color=cmap(k % 20), label=name,
               hatch="//" if name.startswith("paper") else None, capsize=2, error_kw={"lw": 0.8})  # fmt: skip
    ax.set_xticks(np.arange(len(starts)), starts)
    ax.set_xlabel("start")
    ax.set_ylabel("system objective (mean +- sd over trials)")
    ax.set_title("table 1: the lab, 10 trials per start", fontsize=10)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=6.5, ncol=2, loc="lower left")
    fig.tight_layout()
    return save(fig, stem)
