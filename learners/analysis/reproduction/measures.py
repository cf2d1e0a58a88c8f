"""The numbers the findings are judged by: each one number per run, or a statistic of the mean curve, read
from an item's runs. Their intervals are learners/analysis/statistics.py's, as the service's studies' are: Student's t
for one learner, Welch's for two, the bootstrap over runs for a statistic of mean curves (which has no per-run
value that means the same).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from learners.analysis.reproduction.runs import Curves
from learners.analysis.statistics import (
    Interval,
    bootstrap,
    final_mean,
    first_mean,
    moving_average,
    over_runs,
    t_critical,
    t_interval,
)

SMOOTH = 100  # episodes: the moving window of curves whose shape is read (convergence, plateaus, maxima)


def linear_slope(xs: Sequence[float], groups: Sequence[Sequence[float | None]]) -> Interval:
    """Least-squares slope of the group means against xs, with its interval from the groups' standard errors
    (independent groups; normal approximation with the smallest group's t quantile)."""
    means, variances, ns = [], [], []
    for g in groups:
        s = t_interval(g)
        means.append(s.value)
        sd = over_runs(g).sd or 0.0
        variances.append(sd**2 / s.n)
        ns.append(s.n)
    x = np.asarray(xs, dtype=float)
    w = (x - x.mean()) / float(((x - x.mean()) ** 2).sum())
    slope = float(w @ np.asarray(means))
    half = t_critical(min(ns) - 1) * math.sqrt(float((w**2) @ np.asarray(variances)))
    return Interval(slope, slope - half, slope + half, min(ns))


def r_squared(xs: Sequence[float], ys: Sequence[float]) -> float:
    x, y = np.asarray(xs, float), np.asarray(ys, float)
    fit = np.polyval(np.polyfit(x, y, 1), x)
    total = float(((y - y.mean()) ** 2).sum())
    return 1.0 - float(((y - fit) ** 2).sum()) / total if total > 0 else 1.0


# -- per-run numbers from the curves ---------------------------------------------------------------------------


def window(curves: Curves, lo: int, hi: int, metric: str = "objective") -> list[float]:
    """Each run's mean `metric` over episodes lo .. hi - 1; ValueError when the runs are shorter."""
    if curves.n == 0:
        raise ValueError(f"{curves.label}: no finished run")
    if curves.episodes < hi:
        raise ValueError(f"needs episodes {lo}-{hi}; the runs have {curves.episodes}")
    return [float(v) for v in np.nanmean(curves.arrays[metric][:, lo:hi], axis=1)]


def first_to_final(curves: Curves, metric: str = "objective") -> list[float | None]:
    """Each run's change from its first window to its final window (learners/analysis/statistics.py's windows)."""
    if curves.n == 0:
        raise ValueError(f"{curves.label}: no finished run")
    out: list[float | None] = []
    for row in curves.arrays[metric]:
        first, last = first_mean(row), final_mean(row)
        out.append(None if first is None or last is None else last - first)
    return out


def final(curves: Curves, metric: str = "final_performance") -> list[float | None]:
    """Each run's final number (learners/analysis/finals.py: its last 10% of episodes)."""
    if curves.n == 0:
        raise ValueError(f"{curves.label}: no finished run")
    return curves.final(metric)


def smoothing(episodes: int) -> int:
    return max(1, min(SMOOTH, episodes // 10))


def peak(curve: np.ndarray) -> float:
    """The highest point of a smoothed mean curve."""
    return float(np.nanmax(smoothed(curve)))


def max_achieved(curves: Curves) -> Interval:
    """ "Maximum system objective achieved" (figures 10 and 14), read as the paper plots its curves: the highest
    point of the mean curve over runs, smoothed over SMOOTH episodes; bootstrap interval over runs."""
    return bootstrap([curves.arrays["objective"]], lambda means: peak(means[0]))


# -- statistics of mean curves, with bootstrap intervals -------------------------------------------------------


def final_level(curve: np.ndarray) -> float:
    """Where a mean curve ends: the mean of its final window; NaN when the window has no value."""
    level = final_mean(curve)
    return math.nan if level is None else level


def smoothed(curve: np.ndarray) -> np.ndarray:
    w = smoothing(len(curve))
    out = moving_average(curve, w)
    out[: w - 1] = np.nan  # a moving mean needs its whole window
    return out


def episodes_to_converge(curve: np.ndarray, fraction: float = 0.9) -> float:
    """The first episode at which the smoothed mean curve has made `fraction` of its way from its first level
    to its final level (the mean over the last 10%); nan when it never does (or does not move)."""
    s = smoothed(curve)
    w = smoothing(len(curve))
    start = float(np.nanmean(curve[:w]))
    end = final_level(curve)
    if not end > start:
        return math.nan
    hit = np.nonzero(s >= start + fraction * (end - start))[0]
    return float(hit[0]) if hit.size else math.nan


def parity_episode(a: np.ndarray, b: np.ndarray, margin: float) -> float:
    """The first episode from which the smoothed mean curve a never falls more than `margin` below b;
    nan when it never gets there."""
    gap = smoothed(a) - smoothed(b)
    ok = np.where(np.isnan(gap), False, gap >= -margin)
    bad = np.nonzero(~ok)[0]
    if bad.size == 0:
        return 0.0
    last = int(bad[-1])
    return float(last + 1) if last + 1 < len(gap) else math.nan


def stages(curve: np.ndarray, plateau: int = 150, flat: float = 0.05, rise: float = 0.10) -> int:
    """The stages of learning in a mean curve: rises separated by plateaus. A plateau is a stretch of at least
    `plateau` episodes over which the smoothed curve moves by less than `flat` of its whole rise; a stage is a
    rise of at least `rise` of the whole between plateaus (or before the first). Returns the number of stages."""
    s = smoothed(curve)
    s = s[~np.isnan(s)]
    if s.size < plateau:
        return 0
    total = float(np.nanmax(s) - s[0])
    if total <= 0:
        return 0
    # Mark episodes whose next `plateau` episodes stay within flat * total of them.
    n = s.size - plateau
    windows = np.lib.stride_tricks.sliding_window_view(s, plateau + 1)[: n + 1]
    is_flat = (windows.max(axis=1) - windows.min(axis=1)) < flat * total
    count, level, in_plateau = 0, float(s[0]), bool(is_flat[0])
    for i in range(1, len(is_flat)):
        if is_flat[i] and not in_plateau:  # a plateau begins: was the climb to it a stage?
            if s[i] - level >= rise * total:
                count += 1
            in_plateau = True
        elif not is_flat[i] and in_plateau:
            level, in_plateau = float(s[i]), False
    if not in_plateau and s[-1] - level >= rise * total:
        count += 1
    return count
