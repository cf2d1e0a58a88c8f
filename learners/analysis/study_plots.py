"""The figures of a study, as the dashboard's study page draws them, for `evonav study` (PNG and SVG).

- the result against the first axis per learner with 95% confidence-interval error bars (the paper's figures 10
  and 14); with more axes, one line per learner and value of the other axes;
- the learning curves of every point as small multiples (mean over runs per learner, smoothed).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from learners.analysis.figure_files import pyplot, save
from learners.analysis.finals import DESCRIPTIONS
from learners.analysis.palette import learner_colours
from learners.analysis.statistics import default_smoothing, moving_average
from learners.analysis.study import format_value, short_path

SMALL_MULTIPLES_MAX = 36  # points drawn as small multiples; a larger study's figure says how many it left out
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")


def json_key(value: Any) -> str:
    return json.dumps(value, sort_keys=True)


def _numeric(values: Sequence[Any]) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)


def plot_results(rows: Sequence[dict[str, Any]], axes: Sequence[dict[str, Any]], metric: str, stem: Path) -> list[Path]:
    """`metric` against the first axis, a line per learner (and value of the other axes), 95% CI error bars."""
    return save(results_figure(rows, axes, metric), stem)


def results_figure(rows: Sequence[dict[str, Any]], axes: Sequence[dict[str, Any]], metric: str) -> Any:
    """plot_results' figure (matplotlib), for a caller that writes it itself (the server's figures)."""
    plt = pyplot()
    first = axes[0]
    xs = list(first["values"])
    numeric = _numeric(xs)
    position = {json_key(v): (v if numeric else i) for i, v in enumerate(xs)}
    learners = list(dict.fromkeys(r["learner"] for r in rows))
    others = [a["path"] for a in axes[1:]]
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=110)
    lines: dict[tuple, list[dict[str, Any]]] = {}
    for r in rows:
        key = (r["learner"], *(json_key(r["values"].get(p)) for p in others))
        lines.setdefault(key, []).append(r)
    combos = list(dict.fromkeys(k[1:] for k in lines))
    colours = learner_colours([(label, label) for label in learners])  # a label is its kind unless renamed
    for (learner, *rest), group in lines.items():
        group = [r for r in group if r["mean"] is not None]
        if not group:
            continue
        group.sort(key=lambda r: position[json_key(r["values"][first["path"]])])
        x = np.array([position[json_key(r["values"][first["path"]])] for r in group], dtype=float)
        y = np.array([r["mean"] for r in group])
        low = np.array([r["mean"] - r["ci95_low"] if r["ci95_low"] is not None else 0.0 for r in group])
        high = np.array([r["ci95_high"] - r["mean"] if r["ci95_high"] is not None else 0.0 for r in group])
        n = max(r["n"] for r in group)
        label = f"{learner} (n={n})"
        if rest:
            label += " · " + ", ".join(f"{short_path(p)}={v}" for p, v in zip(others, rest, strict=True))
        j = combos.index(tuple(rest))
        ax.errorbar(x, y, yerr=[low, high], capsize=3, lw=1.5, color=colours[learner],
                    marker=MARKERS[j % len(MARKERS)], linestyle=("-", "--", ":", "-.")[j % 4], label=label)  # fmt: skip
    if not numeric:
        ax.set_xticks(range(len(xs)), [format_value(v) for v in xs])
    d = DESCRIPTIONS[metric]
    ax.set_xlabel(short_path(first["path"]))
    ax.set_ylabel(d.label + (f" ({d.unit})" if d.unit else ""))
    ax.set_title(f"{d.label}: mean over runs, 95% confidence interval", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_small_multiples(plan: Any, curves: dict[int, dict[str, list]], stem: Path) -> list[Path]:
    """Every point's learning curves (mean objective over finished runs per learner), one small chart each."""
    plt = pyplot()
    points = plan.points[:SMALL_MULTIPLES_MAX]
    cols = min(6, max(1, math.ceil(math.sqrt(len(points)))))
    rows = max(1, math.ceil(len(points) / cols))
    fig, axs = plt.subplots(rows, cols, figsize=(2.6 * cols, 2.0 * rows + 0.6), dpi=100, sharex=True, sharey=True,
                            squeeze=False)  # fmt: skip
    labels = list(dict.fromkeys(le.label for p in plan.points for le in p.learners))
    colours = learner_colours([(label, label) for label in labels])
    for ax, p in zip(axs.flat, points, strict=False):
        for label, runs in curves.get(p.index, {}).items():
            if not runs:
                continue
            m = np.array([r[: min(map(len, runs))] for r in runs], dtype=float)
            mean = moving_average(m, default_smoothing(m.shape[1])).mean(axis=0)
            ax.plot(np.arange(1, mean.size + 1), mean, lw=1, color=colours[label],
                    label=f"{label} ({len(runs)})")  # fmt: skip
        ax.set_title(", ".join(f"{short_path(k)}={format_value(v)}" for k, v in p.values.items()), fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    for ax in list(axs.flat)[len(points) :]:
        ax.axis("off")
    handles, names = axs.flat[0].get_legend_handles_labels()
    fig.legend(handles, [n.split(" (")[0] for n in names], loc="lower center", ncol=len(labels), fontsize=8)
    left_out = len(plan.points) - len(points)
    title = "learning curves per point: mean objective over runs (moving average)"
    fig.suptitle(title + (f"; {left_out} more points not drawn" if left_out else ""), fontsize=9)
    fig.tight_layout(rect=(0, 0.06, 1, 0.95))
    return save(fig, stem)
