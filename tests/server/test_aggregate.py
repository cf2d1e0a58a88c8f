"""Statistics over runs and the downsampling that keeps extremes, checked against plain loops."""

from __future__ import annotations

import numpy as np
import pytest

from server.services.aggregate import across_runs, bucket_starts, bucket_statistics, matrix


def brute_force(m: np.ndarray, starts: list[int]) -> list[dict]:
    """The documented definitions, one bucket at a time."""
    out = []
    edges = [*starts, m.shape[1]]
    for a, b in zip(edges, edges[1:], strict=False):
        w = m[:, a:b]
        if np.isnan(w).all():
            continue
        cols = [c for c in range(w.shape[1]) if not np.isnan(w[:, c]).all()]
        means = [np.nanmean(w[:, c]) for c in cols]
        # the sample's variance (n - 1) of each episode with 2 runs or more
        variances = [np.nanvar(w[:, c], ddof=1) for c in cols if (~np.isnan(w[:, c])).sum() > 1]
        std = np.sqrt(np.mean(variances)) if variances else np.nan
        out.append({
            "episode": a, "episode_last": a + cols[-1], "mean": np.nanmean(w), "std": std,
            "min": np.nanmin(w), "max": np.nanmax(w), "mean_min": min(means), "mean_max": max(means),
            "n": int((~np.isnan(w)).any(axis=1).sum()),
        })  # fmt: skip
    return out


@pytest.mark.parametrize("points", [None, 7, 50, 100, 1000])
def test_bucket_statistics_match_the_definitions(points: int | None) -> None:
    rng = np.random.default_rng(3)
    m = rng.normal(size=(5, 100))
    m[3, 60:] = np.nan  # a run that is behind
    m[4, :] = np.nan  # a run that has not started
    starts = bucket_starts(100, points)
    got = bucket_statistics(m, starts)
    want = brute_force(m, starts.tolist())
    assert len(got["mean"]) == len(want)
    for key in want[0]:
        np.testing.assert_allclose(got[key], [w[key] for w in want], err_msg=key, atol=1e-12)


def test_without_downsampling_every_episode_is_its_own_bucket() -> None:
    m = np.array([[1.0, 2.0, 3.0], [3.0, 4.0, np.nan]])
    s = bucket_statistics(m, bucket_starts(3, None))
    np.testing.assert_array_equal(s["episode"], [0, 1, 2])
    np.testing.assert_array_equal(s["mean"], [2.0, 3.0, 3.0])
    np.testing.assert_array_equal(s["mean_min"], s["mean"])
    np.testing.assert_array_equal(s["n"], [2, 2, 1])
    np.testing.assert_array_equal(s["std"], [np.sqrt(2), np.sqrt(2), np.nan])  # the sample's; none of one run


def test_a_narrow_spike_survives_downsampling() -> None:
    m = np.zeros((3, 2000))
    m[:, 1234] = 50.0  # one episode where every run did very well
    m[1, 777] = -80.0  # one bad episode of one run
    s = bucket_statistics(m, bucket_starts(2000, 20))
    assert s["mean"].size == 20
    assert s["max"].max() == 50.0 and s["mean_max"].max() == 50.0
    assert s["min"].min() == -80.0
    assert s["mean"].max() < 50.0  # the bucket mean alone would hide the spike: that is why extremes are kept


def test_buckets_do_not_move_while_an_experiment_trains() -> None:
    starts = bucket_starts(2000, 10)
    early = bucket_statistics(np.ones((2, 450)), starts)
    late = bucket_statistics(np.ones((2, 1900)), starts)
    np.testing.assert_array_equal(late["episode"][: early["episode"].size], early["episode"])
    assert early["episode_last"][-1] == 449  # the bucket being filled ends where the data ends


def test_per_run_values_are_each_runs_bucket_mean() -> None:
    m = np.arange(12, dtype=float).reshape(2, 6)
    m[1, 4:] = np.nan
    s = bucket_statistics(m, bucket_starts(6, 3), per_run=True)
    np.testing.assert_array_equal(s["run_values"][0], [0.5, 2.5, 4.5])
    np.testing.assert_array_equal(s["run_values"][1][:2], [6.5, 8.5])
    assert np.isnan(s["run_values"][1][2])


def test_empty_inputs() -> None:
    assert bucket_statistics(np.empty((0, 0)), bucket_starts(10, None))["mean"].size == 0
    assert bucket_statistics(np.full((2, 5), np.nan), bucket_starts(5, None))["mean"].size == 0
    assert across_runs(np.empty((0, 3)))["mean"].size == 0


def test_matrix_pads_with_nan_and_cuts() -> None:
    m = matrix([np.array([1.0, 2.0]), np.array([1.0, 2.0, 3.0, 4.0])], 3)
    assert m.shape == (2, 3) and np.isnan(m[0, 2]) and m[1, 2] == 3.0


def test_across_runs() -> None:
    m = np.array([[1.0, np.nan, 2.0], [3.0, np.nan, np.nan]])
    s = across_runs(m)
    np.testing.assert_array_equal(s["keep"], [True, False, True])
    np.testing.assert_array_equal(s["mean"], [2.0, 2.0])
    np.testing.assert_array_equal(s["n"], [2, 1])
    np.testing.assert_array_equal(s["std"], [np.sqrt(2), np.nan])
