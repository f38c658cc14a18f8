"""95% intervals for what a bench measures: Wilson's score interval for a rate, a seeded
percentile bootstrap for a median."""

from __future__ import annotations

import numpy as np

Z95 = 1.959963984540054  # the standard normal's 97.5% quantile
RESAMPLES = 1000
BOOTSTRAP_SEED = 0xB007  # the same resamples for the same runs: reproducible intervals


def wilson(successes: int, runs: int, z: float = Z95) -> tuple[float, float]:
    """Wilson's score interval for a rate of ``successes`` in ``runs`` (95% by default).

    Unlike the normal approximation it stays inside [0, 1] and is not empty at 0% or 100%:
    20 of 20 gives (0.839, 1.0).
    """
    if runs <= 0:
        return float("nan"), float("nan")
    p = successes / runs
    denom = 1.0 + z * z / runs
    centre = (p + z * z / (2 * runs)) / denom
    half = z * np.sqrt(p * (1 - p) / runs + z * z / (4 * runs * runs)) / denom
    return max(0.0, float(centre - half)), min(1.0, float(centre + half))


def median_interval(values, resamples: int = RESAMPLES,
                    level: float = 0.95) -> tuple[float, float]:
    """Percentile bootstrap interval of the median of ``values`` (NaNs left out), seeded."""
    x = np.asarray(values, float)
    x = x[~np.isnan(x)]
    if x.size == 0:
        return float("nan"), float("nan")
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    medians = np.median(x[rng.integers(0, x.size, (resamples, x.size))], axis=1)
    tail = (1.0 - level) / 2.0
    low, high = np.quantile(medians, [tail, 1.0 - tail], method="inverted_cdf")
    return float(low), float(high)
