"""Statistics over runs, per episode, and downsampling that keeps each bucket's extremes. Pure numpy.

A learner's curve is a matrix: one row per run, one column per episode, NaN where a run has no point (yet).
Downsampled to N points, the episodes are cut into N buckets of (nearly) equal width over the experiment's
whole length, so bucket edges do not move while an experiment trains, and each bucket reports:

- mean: the mean of every run's value in the bucket;
- std: the root mean of the per-episode sample variances between runs (n - 1, as every sd of evonav's:
  learners/analysis/statistics.py), over the bucket's episodes that have 2 runs or more; NaN without any (the
  spread between runs, not the trend);
- min, max: the smallest and largest value of any run in the bucket (the band's envelope);
- mean_min, mean_max: the lowest and highest per-episode mean in the bucket, so a dip or a peak of the mean
  curve narrower than a bucket still shows;
- n: the runs with a value in the bucket.
Without downsampling each episode is its own bucket, and mean_min = mean_max = mean.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def matrix(series: Sequence[np.ndarray], length: int) -> np.ndarray:
    """Stack runs' series into a (runs x length) matrix, NaN-padded (and cut to `length`)."""
    m = np.full((len(series), length), np.nan)
    for i, s in enumerate(series):
        k = min(length, s.size)
        m[i, :k] = s[:k]
    return m


def bucket_starts(episodes: int, points: int | None) -> np.ndarray:
    """First episode of each bucket: every episode, or `points` buckets of near-equal width."""
    if points is None or points >= episodes:
        return np.arange(episodes)
    return np.unique(np.linspace(0, episodes, points + 1)[:-1].astype(np.int64))


def bucket_statistics(m: np.ndarray, starts: np.ndarray, *, per_run: bool = False) -> dict[str, np.ndarray]:
    """Bucket statistics of matrix `m` (see the module's docstring); buckets without any value are left out."""
    runs, episodes = m.shape
    starts = starts[starts < episodes] if episodes else starts[:0]
    if starts.size == 0 or runs == 0:
        empty = np.empty(0)
        out = {k: empty for k in ("mean", "std", "min", "max", "mean_min", "mean_max")}
        out |= {"episode": np.empty(0, np.int64), "episode_last": np.empty(0, np.int64), "n": np.empty(0, np.int64)}
        if per_run:
            out["run_values"] = np.empty((runs, 0))
        return out
    valid = ~np.isnan(m)
    filled = np.where(valid, m, 0.0)
    n_e = valid.sum(axis=0)
    has = n_e > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_e = filled.sum(axis=0) / n_e
        spread = n_e > 1
        var_e = (np.where(valid, m - mean_e, 0.0) ** 2).sum(axis=0) / np.where(spread, n_e - 1, 1)
        values_b = np.add.reduceat(n_e, starts)
        mean_b = np.add.reduceat(filled.sum(axis=0), starts) / values_b
        episodes_b = np.add.reduceat(has.astype(np.int64), starts)
        spread_b = np.add.reduceat(spread.astype(np.int64), starts)
        std_b = np.sqrt(np.add.reduceat(np.where(spread, var_e, 0.0), starts) / spread_b)
    min_b = np.minimum.reduceat(np.where(valid, m, np.inf).min(axis=0, initial=np.inf), starts)
    max_b = np.maximum.reduceat(np.where(valid, m, -np.inf).max(axis=0, initial=-np.inf), starts)
    mean_min = np.fmin.reduceat(np.where(has, mean_e, np.nan), starts)
    mean_max = np.fmax.reduceat(np.where(has, mean_e, np.nan), starts)
    last_b = np.maximum.reduceat(np.where(has, np.arange(episodes), -1), starts)
    run_counts = np.add.reduceat(valid.astype(np.int64), starts, axis=1)
    keep = episodes_b > 0
    out = {
        "episode": starts[keep],
        "episode_last": last_b[keep],
        "mean": mean_b[keep],
        "std": std_b[keep],
        "min": min_b[keep],
        "max": max_b[keep],
        "mean_min": mean_min[keep],
        "mean_max": mean_max[keep],
        "n": (run_counts > 0).sum(axis=0)[keep],
    }
    if per_run:
        with np.errstate(invalid="ignore", divide="ignore"):
            out["run_values"] = (np.add.reduceat(filled, starts, axis=1) / run_counts)[:, keep]
    return out


def across_runs(m: np.ndarray) -> dict[str, np.ndarray]:
    """Per column (no buckets): mean, std, min, max and count of runs, columns without values left out."""
    valid = ~np.isnan(m)
    n = valid.sum(axis=0)
    keep = n > 0
    m, valid, n = m[:, keep], valid[:, keep], n[keep]
    filled = np.where(valid, m, 0.0)
    mean = filled.sum(axis=0) / n
    with np.errstate(invalid="ignore", divide="ignore"):  # the sample's sd, NaN for one run
        std = np.sqrt((np.where(valid, m - mean, 0.0) ** 2).sum(axis=0) / (n - 1))
    return {
        "keep": keep,
        "mean": mean,
        "std": std,
        "min": np.where(valid, m, np.inf).min(axis=0, initial=np.inf),
        "max": np.where(valid, m, -np.inf).max(axis=0, initial=-np.inf),
        "n": n,
    }
