"""The statistics module's rules (learners/analysis/statistics.py): the final and first windows (ceil, NaN left out),
the summary over runs (the sample sd), Student's t quantiles and intervals, Welch's interval and its verdict, the
paired interval, the per-episode band, the bootstrap, and the NaN-aware moving average of curves. Intervals are
checked against values computed by hand from a t table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from learners.analysis.statistics import (
    Summary,
    bootstrap,
    final_mean,
    final_means,
    final_window,
    first_mean,
    moving_average,
    over_runs,
    paired_interval,
    per_episode,
    t_cdf,
    t_critical,
    t_critical_many,
    t_interval,
    t_quantile,
    verdict,
    welch,
    welch_interval,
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
    s = over_runs([1.0, 2.0, 3.0, 4.0, None, float("nan")])  # unfinished runs (None, NaN) are left out
    assert s.n == 4 and s.mean == 2.5
    assert s.sd == pytest.approx(math.sqrt(5 / 3))  # the sample sd, n - 1
    half = TABLE[3] * math.sqrt(5 / 3) / 2
    assert (s.ci95_low, s.ci95_high) == pytest.approx((2.5 - half, 2.5 + half), abs=1e-3)
    assert over_runs([]) == Summary(0, None, None, None, None)
    assert over_runs([7.0]) == Summary(1, 7.0, None, None, None)  # one run: a mean, no interval


def test_the_interval_covers_the_true_mean_95_percent_of_the_time() -> None:
    # With 5 runs a normal-quantile interval would cover about 87%: this checks that t is used, and used right.
    rng = np.random.default_rng(12)
    covered = 0
    trials = 4000
    for _ in range(trials):
        s = over_runs(rng.normal(3.0, 2.0, size=5))
        covered += s.ci95_low <= 3.0 <= s.ci95_high
    assert 0.935 <= covered / trials <= 0.965


def test_welch_covers_the_true_difference_with_unequal_variances_and_sizes() -> None:
    rng = np.random.default_rng(5)
    covered = 0
    trials = 3000
    for _ in range(trials):
        a = over_runs(rng.normal(1.0, 1.0, size=5))
        b = over_runs(rng.normal(0.0, 3.0, size=12))
        d = welch(a, b)
        covered += d.ci95_low <= 1.0 <= d.ci95_high
        assert 4 <= d.df <= 15  # between min(n) - 1 and n_a + n_b - 2
    assert 0.935 <= covered / trials <= 0.965


def test_welch_on_a_textbook_case() -> None:
    # R: t.test(c(1, 2, 3, 4), c(3, 4, 5, 6, 7)) gives t = -2.6112, df = 6.9808, 95% CI [-4.7652, -0.2348].
    d = welch(over_runs([1, 2, 3, 4]), over_runs([3, 4, 5, 6, 7]))
    assert d.difference == -2.5
    assert d.df == pytest.approx(6.9808, abs=1e-4)
    assert (d.ci95_low, d.ci95_high) == pytest.approx((-4.7652, -0.2348), abs=1e-4)
    assert d.verdict == "below"


def test_the_verdict_reads_the_interval() -> None:
    assert verdict(0.1, 2.0) == "exceeds"
    assert verdict(-2.0, -0.1) == "below"
    assert verdict(-0.1, 2.0) == "matches"
    assert verdict(0.0, 2.0) == "matches"  # exceeds only when the interval excludes 0
    clear = welch(over_runs([10, 11, 12, 10, 11]), over_runs([1, 2, 1, 2, 1]))
    assert clear.verdict == "exceeds" and clear.ci95_low > 0


def test_welch_with_too_few_runs_or_no_spread() -> None:
    few = welch(over_runs([1.0]), over_runs([1.0, 2.0]))
    assert few.verdict is None and few.ci95_low is None and few.difference == -0.5
    exact = welch(over_runs([2.0, 2.0, 2.0]), over_runs([1.0, 1.0]))  # deterministic learners: exact difference
    assert (exact.difference, exact.ci95_low, exact.ci95_high, exact.verdict) == (1.0, 1.0, 1.0, "exceeds")
    same = welch(over_runs([2.0, 2.0]), over_runs([2.0, 2.0]))
    assert same.verdict == "matches"


def test_moving_average_is_trailing_and_leaves_missing_points_missing() -> None:
    m = np.array([[1.0, 2.0, 3.0, 4.0, np.nan], [1.0, np.nan, 3.0, 5.0, 7.0]])
    out = moving_average(m, 2)
    assert out[0, :4].tolist() == [1.0, 1.5, 2.5, 3.5] and np.isnan(out[0, 4])
    assert np.isnan(out[1, 1]) and out[1, [0, 2, 3, 4]].tolist() == [1.0, 3.0, 4.0, 6.0]
    assert moving_average(m, 1) is not None and np.array_equal(moving_average(m, 1), m, equal_nan=True)


@pytest.mark.parametrize(("episodes", "window"), [(0, 1), (1, 1), (10, 1), (11, 2), (45, 5), (2000, 200)])
def test_the_final_window_is_a_tenth_rounded_up(episodes: int, window: int) -> None:
    assert final_window(episodes) == window  # 45 episodes: 5, where rounding down would judge on 4


def test_the_windows_leave_missing_points_out_without_widening() -> None:
    curve = np.arange(45, dtype=float)  # windows of 5: the first 0-4, the last 40-44
    assert first_mean(curve) == 2.0 and final_mean(curve) == 42.0
    curve[[0, 44]] = np.nan
    assert first_mean(curve) == 2.5 and final_mean(curve) == 41.5  # 1-4 and 40-43, not 1-5 and 39-43
    curve[40:] = np.nan
    assert final_mean(curve) is None  # no value in the window: no number, never NaN
    assert final_mean([]) is None and first_mean([]) is None
    with pytest.raises(ValueError, match="1-D"):
        final_mean(np.zeros((2, 3)))


def test_final_means_per_run_over_the_first_episodes() -> None:
    runs = np.array([np.arange(20.0), np.full(20, np.nan)])
    assert final_means(runs) == [18.5, None]  # the last 2 of 20
    assert final_means(runs, 11) == [9.5, None]  # the last 2 of the first 11: episodes 9 and 10


def test_the_t_interval_by_hand() -> None:
    iv = t_interval([1.0, 2.0, 3.0, None])  # mean 2, sd 1, t(0.975, 2) = 4.303: 2 +- 4.303 / sqrt(3)
    assert (iv.value, iv.n) == (2.0, 3)
    assert (iv.low, iv.high) == pytest.approx((2 - 2.4843, 2 + 2.4843), abs=1e-3)
    with pytest.raises(ValueError, match="at least 2"):
        t_interval([1.0, float("nan")])


def test_the_paired_interval_by_hand() -> None:
    # differences 1, 1, 0.9: mean 0.96667, sd 0.057735; half-width 4.303 * 0.057735 / sqrt(3) = 0.14343
    iv = paired_interval([2.0, 3.0, 4.0], [1.0, 2.0, 3.1])
    assert iv.value == pytest.approx(0.96667, abs=1e-5)
    assert (iv.low, iv.high) == pytest.approx((0.96667 - 0.14343, 0.96667 + 0.14343), abs=1e-4)


def test_the_welch_interval_is_welchs_difference() -> None:
    iv = welch_interval([1, 2, 3, 4], [3, 4, 5, 6, 7])  # the textbook case above
    assert (iv.value, iv.n) == (-2.5, 4)
    assert (iv.low, iv.high) == pytest.approx((-4.7652, -0.2348), abs=1e-4)
    assert iv.below(0) and iv.above(-5) and iv.within(-5, 0)
    with pytest.raises(ValueError, match="at least 2"):
        welch_interval([1.0], [1.0, 2.0])


def test_the_band_per_episode_by_hand() -> None:
    band = per_episode(np.array([[1.0, 2.0, 7.0], [3.0, np.nan, np.nan], [5.0, 6.0, np.nan]]))
    assert band.n.tolist() == [3, 2, 1] and band.mean.tolist() == [3.0, 4.0, 7.0]
    # episode 0: sd sqrt((4 + 0 + 4) / 2) = 2, half-width 4.303 * 2 / sqrt(3); episode 1: sd sqrt(8), 12.706 / 1
    assert band.sd[:2] == pytest.approx([2.0, math.sqrt(8)])
    assert band.ci95[:2] == pytest.approx([TABLE[2] * 2 / math.sqrt(3), TABLE[1] * 2.0], abs=2e-3)
    assert np.isnan(band.sd[2]) and np.isnan(band.ci95[2])  # one run: no spread known, not a spread of 0


def test_the_bootstrap_by_hand() -> None:
    # Two runs, 0 and 1: a resample's mean is 0, 0.5 or 1 (1/4, 1/2, 1/4), so the 95% percentile interval is [0, 1].
    iv = bootstrap([np.array([[0.0], [1.0]])], lambda means: float(means[0][0]))
    assert (iv.value, iv.low, iv.high, iv.n) == (0.5, 0.0, 1.0, 2)
    again = bootstrap([np.array([[0.0], [1.0]])], lambda means: float(means[0][0]))
    assert again == iv  # seeded
    with pytest.raises(ValueError, match="at least 2"):
        bootstrap([np.array([[0.0]])], lambda means: 0.0)
    with pytest.raises(ValueError, match="undefined"):
        bootstrap([np.array([[0.0], [1.0]])], lambda means: math.nan)


def test_a_chart_gives_each_learner_its_kinds_colour_and_a_second_of_a_kind_another() -> None:
    from learners.analysis.palette import LEARNER_COLOURS, OTHER_COLOURS, learner_colours

    colours = learner_colours(
        [("rule-based", "rule-based"), ("ne slow", "neuroevolution"), ("ne fast", "neuroevolution"), ("x", "?")]
    )
    assert colours["rule-based"] == LEARNER_COLOURS["rule-based"]
    assert colours["ne slow"] == LEARNER_COLOURS["neuroevolution"]
    assert [colours["ne fast"], colours["x"]] == list(OTHER_COLOURS[:2])
    assert len(set(colours.values())) == 4


def test_the_default_smoothing_is_two_percent_of_the_run_rounded_half_up_as_the_page_does() -> None:
    from learners.analysis.statistics import default_smoothing

    assert [default_smoothing(n) for n in (0, 10, 25, 100, 125, 2000, 8000)] == [1, 1, 1, 2, 3, 40, 160]


def test_the_exponential_average_is_tensorboards_debiased_one_and_skips_nan() -> None:
    from learners.analysis.statistics import exponential_average

    values = np.array([[1.0, np.nan, 3.0, 5.0], [2.0, 2.0, 2.0, 2.0]])
    # by hand, TensorBoard's rule: last = 0.6 last + 0.4 v, divided by 1 - 0.6^k after the k-th value
    a1 = 0.4 * 1.0
    a2 = 0.6 * a1 + 0.4 * 3.0
    a3 = 0.6 * a2 + 0.4 * 5.0
    expected = [1.0, np.nan, a2 / (1 - 0.6**2), a3 / (1 - 0.6**3)]
    got = exponential_average(values, 0.6)
    np.testing.assert_allclose(got[0], expected)
    np.testing.assert_allclose(got[1], [2.0, 2.0, 2.0, 2.0])  # a constant stays itself: the debiasing
    assert exponential_average(values, 0.0) is not None and np.array_equal(
        exponential_average(values, 0.0), values, equal_nan=True
    )
    with pytest.raises(ValueError, match="up to"):
        exponential_average(values, 1.0)
