"""Learning curves in the style of the paper's figures: the mean over runs per learner, +- the sample standard
deviation over runs (learners/analysis/statistics.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from learners.analysis.figure_files import pyplot
from learners.analysis.palette import learner_colours
from learners.analysis.statistics import default_smoothing, moving_average, per_episode


def curve_matrix(outcomes, learner: str) -> np.ndarray:
    """(runs, episodes) objectives of one learner."""
    rows = [[p.objective for p in o.points] for o in outcomes if o.learner == learner]
    n = min(len(r) for r in rows)
    return np.array([r[:n] for r in rows], dtype=np.float64)


def plot_curves(
    outcomes, path: Path, title: str = "", window: int | None = None, boundaries: list[tuple[int, str]] = ()
) -> None:
    """`boundaries`: a staged experiment's (first episode, name) of each stage after the first, drawn as lines."""
    plt = pyplot()
    learners = list(dict.fromkeys(o.learner for o in outcomes))
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=110)
    colours = learner_colours([(label, label) for label in learners])  # a label is its kind unless renamed
    for label in learners:
        m = curve_matrix(outcomes, label)
        w = window or default_smoothing(m.shape[1])
        band = per_episode(moving_average(m, w))
        mean, std = band.mean, band.sd
        x = np.arange(1, m.shape[1] + 1)
        colour = colours[label]
        ax.plot(x, mean, color=colour, lw=1.6, label=f"{label} ({m.shape[0]} runs)")
        ax.fill_between(x, mean - std, mean + std, color=colour, alpha=0.18, lw=0)
    for first, name in boundaries:
        ax.axvline(first + 0.5, color="#555", ls=":", lw=1.2)
        ax.annotate(name, (first + 0.5, 1.0), xycoords=("data", "axes fraction"), xytext=(3, -12),
                    textcoords="offset points", fontsize=8, color="#555")  # fmt: skip
    ax.set_xlabel("episode")
    ax.set_ylabel("objective R(s) (eq. 1), moving average")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
