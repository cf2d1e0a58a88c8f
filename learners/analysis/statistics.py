"""The project's statistics, one rule each: the final window of a run, the summary over runs, the intervals
and the bootstrap. The service (a study's results and comparisons, curve bands), `evonav train`, `evonav study`,
the transfer report and the reproduction of the paper all read their numbers through here, so a number means
the same thing everywhere:

- *the final window* of a curve of n episodes is its last ceil(n / 10), at least 1 (2000 episodes: the last
  200; 45: the last 5). Rounding up means a short run is never judged on less than a tenth of it. An episode
  without a value (NaN: a point not stored) is left out of the mean and does not widen the window; a window
  with no value has no mean (None, never NaN). *The first window* is the first ceil(n / 10) by the same rule:
  where a curve starts;
- *the summary over runs* of one number per run: n, the mean, the sample standard deviation (ddof = 1: the runs
  are a sample of the runs the learner could have had, each with its own seed) and the 95% confidence interval
  of the mean, mean +- t(0.975, n - 1) * sd / sqrt(n). None and NaN (unfinished runs) are left out; below 2
  runs there is no sd and no interval (None), never a 0 that would read as "no spread";
- *intervals*, all 95%: Student's t for one learner's mean (and, per episode, for a band of curves); Welch's
  for the difference of two learners' means (unequal variances, Welch-Satterthwaite degrees of freedom), with a
  verdict that reads it: `exceeds` when it lies above 0, `below` when below, `matches` when it contains 0
  ("no difference shown at this number of runs", not "equal"); a paired t interval for differences over the
  same starts;
- *the bootstrap*, for a statistic of mean curves that has no per-run value meaning the same (the episode at
  which the mean curve converges, say): each group's runs resampled with replacement, independently, 1000 times,
  the statistic recomputed on the resampled mean curves, and the 2.5% and 97.5% quantiles (percentile
  interval); seeded, so a report is reproducible.

No scipy: the t quantile is the inverse of the t distribution's CDF (the regularised incomplete beta function),
found by Newton's method from the Cornish-Fisher expansion.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass
from functools import lru_cache
from statistics import NormalDist
from typing import Literal

import numpy as np

CONFIDENCE = 0.95
FINAL_DIVISOR = 10  # the final window is the last 1 / FINAL_DIVISOR of a curve's episodes
DDOF = 1  # the standard deviation over runs is the sample's
BOOTSTRAP_DRAWS = 1000
Verdict = Literal["exceeds", "matches", "below"]


# -- the t distribution ----------------------------------------------------------------------------------------


def _beta_fraction(a: float, b: float, x: float) -> float:
    """The continued fraction of the incomplete beta function (modified Lentz), for x < (a + 1) / (a + b + 2)."""
    tiny = 1e-300
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1.0)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 500):
        m2 = 2 * m
        even = m * (b - m) * x / ((a + m2 - 1) * (a + m2))
        odd = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1))
        for numerator in (even, odd):
            d = 1.0 + numerator * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + numerator / c
            c = c if abs(c) > tiny else tiny
            h *= d * c
        if abs(d * c - 1.0) < 1e-15:
            break
    return h


def _incomplete_beta(a: float, b: float, x: float) -> float:
    """The regularised incomplete beta function I_x(a, b)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    log_front = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    if x < (a + 1.0) / (a + b + 2.0):
        return math.exp(log_front) * _beta_fraction(a, b, x) / a
    return 1.0 - math.exp(log_front) * _beta_fraction(b, a, 1.0 - x) / b


def t_cdf(t: float, df: float) -> float:
    """P(T <= t) for Student's t with `df` degrees of freedom (df > 0, not necessarily whole)."""
    tail = 0.5 * _incomplete_beta(df / 2.0, 0.5, df / (df + t * t))
    return 1.0 - tail if t > 0 else tail


def _t_pdf(t: float, df: float) -> float:
    log_c = math.lgamma((df + 1) / 2) - math.lgamma(df / 2) - 0.5 * math.log(df * math.pi)
    return math.exp(log_c - (df + 1) / 2 * math.log1p(t * t / df))


@lru_cache(maxsize=4096)
def t_quantile(p: float, df: float) -> float:
    """The p-quantile of Student's t with `df` degrees of freedom: t_cdf(t_quantile(p, df), df) == p."""
    if not 0.0 < p < 1.0:
        raise ValueError(f"p must be between 0 and 1 (exclusive), got {p}")
    if not df > 0:
        raise ValueError(f"degrees of freedom must be positive, got {df}")
    if p < 0.5:
        return -t_quantile(1.0 - p, df)
    if df == 1:  # Cauchy
        return math.tan(math.pi * (p - 0.5))
    if df == 2:
        return (2 * p - 1) / math.sqrt(2 * p * (1 - p))
    if math.isinf(df) or df > 1e7:
        return NormalDist().inv_cdf(p)
    z = NormalDist().inv_cdf(p)
    # Cornish-Fisher: within 1e-3 of the answer for df >= 3, close enough for Newton to finish in a few steps.
    t = (
        z
        + (z**3 + z) / (4 * df)
        + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2)
        + (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / (384 * df**3)
        + (79 * z**9 + 776 * z**7 + 1482 * z**5 - 1920 * z**3 - 945 * z) / (92160 * df**4)
    )
    for _ in range(50):
        step = (t_cdf(t, df) - p) / _t_pdf(t, df)
        t = max(t - step, t / 2)  # never across 0: the answer is positive for p > 0.5
        if abs(step) < 1e-12 * max(1.0, abs(t)):
            break
    return t


def t_critical(df: float, confidence: float = CONFIDENCE) -> float:
    """The half-width multiplier of a two-sided interval: t(1 - (1 - confidence) / 2, df)."""
    return t_quantile(1.0 - (1.0 - confidence) / 2.0, df)


def t_critical_many(df: np.ndarray, confidence: float = CONFIDENCE) -> np.ndarray:
    """t_critical for an array of degrees of freedom (NaN where df < 1); one quantile per distinct value."""
    df = np.asarray(df, dtype=np.float64)
    out = np.full(df.shape, np.nan)
    for value in np.unique(df[np.isfinite(df) & (df >= 1)]):
        out[df == value] = t_critical(float(value), confidence)
    return out


# -- the final window -------------------------------------------------------------------------------------------


def final_window(episodes: int) -> int:
    """How many of a curve's last episodes its final mean averages: ceil(episodes / 10), at least 1."""
    if episodes < 0:
        raise ValueError(f"a run has 0 or more episodes, not {episodes}")
    return max(1, -(-episodes // FINAL_DIVISOR))


def _window_mean(window: np.ndarray) -> float | None:
    window = window[~np.isnan(window)]
    return float(window.mean()) if window.size else None


def _curve(values: Sequence[float] | np.ndarray) -> np.ndarray:
    v = np.asarray(values, dtype=np.float64)
    if v.ndim != 1:
        raise ValueError(f"expected one value per episode (a 1-D sequence), got shape {v.shape}")
    return v


def final_mean(values: Sequence[float] | np.ndarray) -> float | None:
    """The mean of a curve's final window, NaN left out; None when the window holds no number."""
    v = _curve(values)
    return _window_mean(v[-final_window(v.size) :])


def first_mean(values: Sequence[float] | np.ndarray) -> float | None:
    """The mean of a curve's first window (as many episodes as its final window), NaN left out; None without a
    number."""
    v = _curve(values)
    return _window_mean(v[: final_window(v.size)])


def final_means(curves: np.ndarray, episodes: int | None = None) -> list[float | None]:
    """final_mean of each row of a runs x episodes matrix, over its first `episodes` columns (all by default)."""
    m = np.asarray(curves, dtype=np.float64)
    return [final_mean(row) for row in (m if episodes is None else m[:, :episodes])]


# Below this many runs an interval is reported with a warning: with 2 runs Student's t is 12.71 and the interval
# rests on one degree of freedom, so it says little about where the mean is.
FEW_RUNS = 3


def small_sample_warning(what: str, n: int) -> str | None:
    """A sentence saying why an interval over `n` runs says little, or None when n is enough (or 0: no number)."""
    if n <= 0 or n >= FEW_RUNS:
        return None
    if n == 1:
        return f"{what}: 1 run, so no interval; one run says nothing about another seed's"
    return (
        f"{what}: {n} runs, so its 95% interval rests on {n - 1} degree{'s' * (n > 2)} of freedom "
        f"(Student's t {t_critical(n - 1):.2f}, against 1.96 for many runs) and says little; more runs narrow it"
    )


def default_smoothing(episodes: int) -> int:
    """The moving average's window a curve of `episodes` is drawn with unless asked otherwise: 2% of the run
    (40 episodes of 2000), so per-episode noise reads as a trend whose steps still show. The dashboard's
    web/lib/chart-state.js autoSmooth is the same rule."""
    return max(1, int(episodes / 50 + 0.5))  # rounds half up, as JavaScript's Math.round


def exponential_average(values: np.ndarray, weight: float) -> np.ndarray:
    """TensorBoard's smoothing along the last axis: an exponential moving average with weight `weight` on the
    past (0: none; 0.9: about the last 10 values), debiased so the first points are not pulled towards 0.
    NaN-aware as moving_average: a NaN is skipped (the average carries over it) and stays NaN."""
    values = np.asarray(values, dtype=np.float64)
    if weight <= 0:
        return values
    if not weight < 1:
        raise ValueError(f"an exponential average's weight is from 0 up to (not including) 1, not {weight}")
    out = np.full(values.shape, np.nan)
    flat, result = values.reshape(-1, values.shape[-1]), out.reshape(-1, values.shape[-1])
    last = np.zeros(flat.shape[0])
    seen = np.zeros(flat.shape[0])
    for i in range(flat.shape[1]):
        v = flat[:, i]
        valid = ~np.isnan(v)
        last = np.where(valid, last * weight + (1.0 - weight) * np.where(valid, v, 0.0), last)
        seen += valid
        with np.errstate(invalid="ignore", divide="ignore"):
            result[:, i] = np.where(valid, last / (1.0 - weight**seen), np.nan)
    return out


def moving_average(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing moving average along the last axis over `window` values, NaN-aware: each point averages the
    values it has among itself and the window - 1 before it (the first points average what exists so far), and
    a point without a value of its own stays NaN (a run that has not got there yet)."""
    values = np.asarray(values, dtype=np.float64)
    if window <= 1:
        return values
    valid = ~np.isnan(values)
    sums = np.cumsum(np.where(valid, values, 0.0), axis=-1)
    counts = np.cumsum(valid, axis=-1)
    sums[..., window:] = sums[..., window:] - sums[..., :-window].copy()
    counts[..., window:] = counts[..., window:] - counts[..., :-window].copy()
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(valid, sums / counts, np.nan)


# -- over runs -------------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Summary:
    """Statistics over runs of one number per run. Unknown (None) where there are too few runs for it."""

    n: int
    mean: float | None
    sd: float | None  # sample standard deviation (ddof = 1); None below 2 runs
    ci95_low: float | None  # Student's t interval of the mean; None below 2 runs
    ci95_high: float | None

    def as_dict(self) -> dict[str, float | int | None]:
        return asdict(self)


def _finite(values: Iterable[float | None]) -> list[float]:
    return [float(v) for v in values if v is not None and math.isfinite(v)]


def over_runs(values: Iterable[float | None]) -> Summary:
    """n, mean, sample sd and the 95% t interval of the mean; None and NaN values (unfinished runs) left out."""
    xs = _finite(values)
    n = len(xs)
    if n == 0:
        return Summary(0, None, None, None, None)
    mean = math.fsum(xs) / n
    if n == 1:
        return Summary(1, mean, None, None, None)
    sd = math.sqrt(math.fsum((x - mean) ** 2 for x in xs) / (n - DDOF))
    half = t_critical(n - 1) * sd / math.sqrt(n)
    return Summary(n, mean, sd, mean - half, mean + half)


@dataclass(frozen=True, slots=True)
class PerEpisode:
    """Statistics over runs per episode of a runs x episodes matrix: NaN where too few runs have a value."""

    mean: np.ndarray
    sd: np.ndarray  # sample standard deviation (ddof = 1); NaN below 2 runs
    ci95: np.ndarray  # the half-width of the t interval of the mean; NaN below 2 runs
    n: np.ndarray  # the runs with a value


def per_episode(curves: np.ndarray) -> PerEpisode:
    """over_runs at every episode (column), as arrays: a band of learning curves."""
    m = np.asarray(curves, dtype=np.float64)
    valid = ~np.isnan(m)
    n = valid.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(valid, m, 0.0).sum(axis=0) / n
        sd = np.sqrt((np.where(valid, m - mean, 0.0) ** 2).sum(axis=0) / (n - DDOF))
        sd = np.where(n > DDOF, sd, np.nan)
        ci95 = t_critical_many(n - 1.0) * sd / np.sqrt(n)
    return PerEpisode(mean, sd, ci95, n)


# -- intervals -------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Interval:
    """A number with its 95% interval and what it rests on (n runs, or n draws)."""

    value: float
    low: float
    high: float
    n: int

    def text(self, digits: int = 2, unit: str = "") -> str:
        f = f"{{:.{digits}f}}"
        return f"{f.format(self.value)}{unit} [{f.format(self.low)}, {f.format(self.high)}]"

    def above(self, x: float = 0.0) -> bool:
        return self.low > x

    def below(self, x: float = 0.0) -> bool:
        return self.high < x

    def within(self, lo: float, hi: float) -> bool:
        return lo <= self.low and self.high <= hi


def t_interval(values: Iterable[float | None]) -> Interval:
    """The mean over runs with Student's t interval; ValueError when fewer than 2 runs have the number."""
    s = over_runs(values)
    if s.n < 2 or s.mean is None or s.ci95_low is None or s.ci95_high is None:
        raise ValueError(f"needs at least 2 finished runs; {s.n} have it")
    return Interval(s.mean, s.ci95_low, s.ci95_high, s.n)


def paired_interval(a: Sequence[float], b: Sequence[float]) -> Interval:
    """mean(a - b) over pairs (the same starts, say) with Student's t interval."""
    return t_interval([x - y for x, y in zip(a, b, strict=True)])


@dataclass(frozen=True, slots=True)
class Difference:
    """mean(a) - mean(b) with Welch's 95% interval and what it says; None where either side has < 2 runs."""

    n_a: int
    n_b: int
    difference: float | None
    ci95_low: float | None
    ci95_high: float | None
    df: float | None  # Welch-Satterthwaite degrees of freedom
    verdict: Verdict | None

    def as_dict(self) -> dict[str, float | int | str | None]:
        return asdict(self)


def verdict(low: float, high: float) -> Verdict:
    """`exceeds` only when the whole interval is above 0, `below` when it is below 0, else `matches`."""
    if low > 0:
        return "exceeds"
    if high < 0:
        return "below"
    return "matches"


def welch(a: Summary, b: Summary) -> Difference:
    """The difference of two learners' means (a - b) with Welch's 95% confidence interval."""
    if a.n < 2 or b.n < 2 or a.mean is None or b.mean is None or a.sd is None or b.sd is None:
        diff = None if a.mean is None or b.mean is None else a.mean - b.mean
        return Difference(a.n, b.n, diff, None, None, None, None)
    diff = a.mean - b.mean
    va, vb = a.sd**2 / a.n, b.sd**2 / b.n
    se = math.sqrt(va + vb)
    if se == 0.0:
        # Both learners gave the same number in every run (deterministic baselines): the difference is exact.
        return Difference(a.n, b.n, diff, diff, diff, None, verdict(diff, diff))
    df = (va + vb) ** 2 / (va**2 / (a.n - 1) + vb**2 / (b.n - 1))
    half = t_critical(df) * se
    return Difference(a.n, b.n, diff, diff - half, diff + half, df, verdict(diff - half, diff + half))


def welch_interval(a: Iterable[float | None], b: Iterable[float | None]) -> Interval:
    """mean(a) - mean(b) over independent runs with Welch's interval; ValueError when either side has fewer
    than 2 runs."""
    sa, sb = over_runs(a), over_runs(b)
    for s in (sa, sb):
        if s.n < 2:
            raise ValueError(f"needs at least 2 finished runs; {s.n} have it")
    d = welch(sa, sb)
    assert d.difference is not None and d.ci95_low is not None and d.ci95_high is not None
    return Interval(d.difference, d.ci95_low, d.ci95_high, min(d.n_a, d.n_b))


# -- the bootstrap ---------------------------------------------------------------------------------------------


def bootstrap(groups: Sequence[np.ndarray], statistic: Callable[[list[np.ndarray]], float], seed: int = 0) -> Interval:
    """statistic(the mean curve of each group (runs x episodes)), with the bootstrap percentile interval: each
    group's runs resampled with replacement, independently of the others, BOOTSTRAP_DRAWS times. Resamples in
    which the statistic is undefined (NaN) are left out; ValueError when that is most of them, or a group has
    fewer than 2 runs."""
    ns = [g.shape[0] for g in groups]
    if min(ns) < 2:
        raise ValueError(f"needs at least 2 finished runs; {min(ns)} have it")
    rng = np.random.default_rng(seed)
    value = statistic([g.mean(axis=0) for g in groups])
    draws = np.array(
        [statistic([g[rng.integers(0, len(g), len(g))].mean(axis=0) for g in groups]) for _ in range(BOOTSTRAP_DRAWS)]
    )
    draws = draws[np.isfinite(draws)]
    if draws.size < BOOTSTRAP_DRAWS // 2:
        raise ValueError("the statistic is undefined in most resamples of the runs")
    return Interval(value, float(np.quantile(draws, 0.025)), float(np.quantile(draws, 0.975)), min(ns))
