"""Confidence over runs: Student's t quantiles, the t interval of a mean, Welch's interval of a difference and
its verdict, and the NaN-aware moving average of curves (learners/statistics.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from learners.statistics import (
    Summary,
    moving_average,
    summarise,
    t_cdf,
    t_critical,
    t_critical_many,
    t_quantile,
    verdict,
    welch,
)

# Two-sided 95% critical values of Student's t, from any statistics table.
TABLE = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 9: 2.262, 10: 2.228, 19: 2.093, 20: 2.086, 30: 2.042,
         39: 2.023, 60: 2.000, 120: 1.980, math.inf: 1.960}  # fmt: skip


@pytest.mark.parametrize("df", list(TABLE))
def test_critical_values_match_the_table(df: float) -> None:
    assert t_critical(df) == pytest.approx(TABLE[df], abs=6e-4)


@pytest.mark.parametrize("df", [1.0, 1.7, 2.0, 3.3, 6.98, 15.0, 250.5])
@pytest.mark.parametrize("p", [0.6, 0.9, 0.975, 0.995, 0.025])
def test_the_quantile_inverts_the_cdf(p: float, df: float) -> None:
    assert t_cdf(t_quantile(p, df), df) == pytest.approx(p, abs=1e-10)


def test_bad_arguments_say_what_is_allowed() -> None:
    with pytest.raises(ValueError, match="between 0 and 1"):
        t_quantile(1.0, 5)
    with pytest.raises(ValueError, match="positive"):
        t_quantile(0.9, 0)


def test_a_vector_of_degrees_of_freedom() -> None:
    out = t_critical_many(np.array([1.0, 39.0, np.nan, 0.0]))
    assert out[:2] == pytest.approx([TABLE[1], TABLE[39]], abs=6e-4)
    assert np.isnan(out[2:]).all()


def test_summary_of_runs() -> None:
    s = summarise([1.0, 2.0, 3.0, 4.0, None, float("nan")])  # unfinished runs (None, NaN) are left out
    assert s.n == 4 and s.mean == 2.5
    assert s.sd == pytest.approx(math.sqrt(5 / 3))  # the sample sd, n - 1
    half = TABLE[3] * math.sqrt(5 / 3) / 2
    assert (s.ci95_low, s.ci95_high) == pytest.approx((2.5 - half, 2.5 + half), abs=1e-3)
    assert summarise([]) == Summary(0, None, None, None, None)
    assert summarise([7.0]) == Summary(1, 7.0, None, None, None)  # one run: a mean, no interval


def test_the_interval_covers_the_true_mean_95_percent_of_the_time() -> None:
    # With 5 runs a normal-quantile interval would cover about 87%: this checks that t is used, and used right.
    rng = np.random.default_rng(12)
    covered = 0
    trials = 4000
    for _ in range(trials):
        s = summarise(rng.normal(3.0, 2.0, size=5))
        covered += s.ci95_low <= 3.0 <= s.ci95_high
    assert 0.935 <= covered / trials <= 0.965


def test_welch_covers_the_true_difference_with_unequal_variances_and_sizes() -> None:
    rng = np.random.default_rng(5)
    covered = 0
    trials = 3000
    for _ in range(trials):
        a = summarise(rng.normal(1.0, 1.0, size=5))
        b = summarise(rng.normal(0.0, 3.0, size=12))
        d = welch(a, b)
        covered += d.ci95_low <= 1.0 <= d.ci95_high
        assert 4 <= d.df <= 15  # between min(n) - 1 and n_a + n_b - 2
    assert 0.935 <= covered / trials <= 0.965


def test_welch_on_a_textbook_case() -> None:
    # R: t.test(c(1, 2, 3, 4), c(3, 4, 5, 6, 7)) gives t = -2.6112, df = 6.9808, 95% CI [-4.7652, -0.2348].
    d = welch(summarise([1, 2, 3, 4]), summarise([3, 4, 5, 6, 7]))
    assert d.difference == -2.5
    assert d.df == pytest.approx(6.9808, abs=1e-4)
    assert (d.ci95_low, d.ci95_high) == pytest.approx((-4.7652, -0.2348), abs=1e-4)
    assert d.verdict == "below"


def test_the_verdict_reads_the_interval() -> None:
    assert verdict(0.1, 2.0) == "exceeds"
    assert verdict(-2.0, -0.1) == "below"
    assert verdict(-0.1, 2.0) == "matches"
    assert verdict(0.0, 2.0) == "matches"  # exceeds only when the interval excludes 0
    clear = welch(summarise([10, 11, 12, 10, 11]), summarise([1, 2, 1, 2, 1]))
    assert clear.verdict == "exceeds" and clear.ci95_low > 0


def test_welch_with_too_few_runs_or_no_spread() -> None:
    few = welch(summarise([1.0]), summarise([1.0, 2.0]))
    assert few.verdict is None and few.ci95_low is None and few.difference == -0.5
    exact = welch(summarise([2.0, 2.0, 2.0]), summarise([1.0, 1.0]))  # deterministic learners: exact difference
    assert (exact.difference, exact.ci95_low, exact.ci95_high, exact.verdict) == (1.0, 1.0, 1.0, "exceeds")
    same = welch(summarise([2.0, 2.0]), summarise([2.0, 2.0]))
    assert same.verdict == "matches"


def test_moving_average_is_trailing_and_leaves_missing_points_missing() -> None:
    m = np.array([[1.0, 2.0, 3.0, 4.0, np.nan], [1.0, np.nan, 3.0, 5.0, 7.0]])
    out = moving_average(m, 2)
    assert out[0, :4].tolist() == [1.0, 1.5, 2.5, 3.5] and np.isnan(out[0, 4])
    assert np.isnan(out[1, 1]) and out[1, [0, 2, 3, 4]].tolist() == [1.0, 3.0, 4.0, 6.0]
    assert moving_average(m, 1) is not None and np.array_equal(moving_average(m, 1), m, equal_nan=True)
