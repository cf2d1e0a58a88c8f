"""Confidence over runs: Student's t intervals for one learner, Welch's interval for the difference of two.

One implementation for the service (a study's results and comparisons, curve bands), the `evonav study` command
and whatever reproduces the paper from them, so a number means the same thing everywhere:

- a learner's result at a point is one number per run (its final performance, say); over n runs it is reported
  as the mean, the sample standard deviation (n - 1 in the denominator) and the 95% confidence interval of the
  mean, mean +- t(0.975, n - 1) * sd / sqrt(n): runs are independent (each has its own seed), and a mean of a
  few tens of runs is close enough to normal for the t interval to hold;
- two learners at a point are compared by the difference of their means with Welch's 95% interval (unequal
  variances, Welch-Satterthwaite degrees of freedom), and a verdict that reads the interval: `exceeds` when it
  lies above 0, `below` when it lies below 0, `matches` when it contains 0. "Matches" means "no difference
  shown at this number of runs", not "equal".

No scipy: the t quantile is the inverse of the t distribution's
CDF (the regularised incomplete beta function), found by Newton's method from the Cornish-Fisher expansion.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from functools import lru_cache
from statistics import NormalDist
from typing import Literal

import numpy as np

CONFIDENCE = 0.95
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


# -- one learner over runs -------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Summary:
    """Statistics over runs of one number per run. Unknown (None) where there are too few runs for it."""

    n: int
    mean: float | None
    sd: float | None  # sample standard deviation (n - 1); None below 2 runs
    ci95_low: float | None  # Student's t interval of the mean; None below 2 runs
    ci95_high: float | None

    def as_dict(self) -> dict[str, float | int | None]:
        return asdict(self)


def _finite(values: Iterable[float | None]) -> list[float]:
    return [float(v) for v in values if v is not None and math.isfinite(v)]


def summarise(values: Iterable[float | None]) -> Summary:
    """n, mean, sample sd and the 95% t interval of the mean; None and NaN values (unfinished runs) left out."""
    xs = _finite(values)
    n = len(xs)
    if n == 0:
        return Summary(0, None, None, None, None)
    mean = math.fsum(xs) / n
    if n == 1:
        return Summary(1, mean, None, None, None)
    sd = math.sqrt(math.fsum((x - mean) ** 2 for x in xs) / (n - 1))
    half = t_critical(n - 1) * sd / math.sqrt(n)
    return Summary(n, mean, sd, mean - half, mean + half)


# -- two learners ----------------------------------------------------------------------------------------------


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
