"""A run's final performance: one rule, used by `evonav train`, the service, the comparisons and the studies.

The paper judges a learner by where its learning curve ends. Here that is the *final performance* of a run:
the mean objective (equation 1) over its last 10% of episodes, exactly:

- the window is the last ceil(n / 10) episodes of a run of n episodes, and at least one (n = 15 averages the
  last 2 episodes, n = 2000 the last 200); rounding up means a short run is never judged on fewer than 10% of
  its episodes;
- an episode without a value (NaN: a point not stored) is left out of the mean, and does not widen the window;
- a window with no value at all (no episodes, or none stored) has no final performance: None, never NaN.

The same window gives the final fraction of episodes that reached the destination (`final_mean` of the
`reached` values).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

FINAL_DIVISOR = 10  # the window is the last 1 / FINAL_DIVISOR of a run's episodes
FINAL_PERFORMANCE = (
    "a run's mean objective (equation 1) over its last 10% of episodes (the last ceil(n / 10), at least 1, "
    "of its n episodes; episodes without a stored point are left out)"
)


def final_window(episodes: int) -> int:
    """How many of a run's last episodes its final performance averages: ceil(episodes / 10), at least 1."""
    if episodes < 0:
        raise ValueError(f"a run has 0 or more episodes, not {episodes}")
    return max(1, -(-episodes // FINAL_DIVISOR))


def final_mean(values: Sequence[float] | np.ndarray) -> float | None:
    """The mean of the values of the final window, NaN left out; None when the window holds no number."""
    v = np.asarray(values, dtype=np.float64)
    if v.ndim != 1:
        raise ValueError(f"expected one value per episode (a 1-D sequence), got shape {v.shape}")
    window = v[-final_window(v.size) :]
    window = window[~np.isnan(window)]
    return float(window.mean()) if window.size else None


def final_performance(objectives: Sequence[float] | np.ndarray) -> float | None:
    """A run's final performance from its objectives in episode order (see the module's rule)."""
    return final_mean(objectives)
