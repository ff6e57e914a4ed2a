"""The intervals every table and figure reports: 95% Wilson for rates, 95% t for means."""

from __future__ import annotations

import numpy as np
from scipy.special import stdtrit

Z95 = 1.959963984540054  # the standard normal's 97.5% quantile


def wilson(successes: np.ndarray | float, n: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """95% Wilson score interval of a binomial rate -> (low, high); NaN where n = 0."""
    successes, n = np.asarray(successes, dtype=float), np.asarray(n, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = successes / n
        denominator = 1 + Z95**2 / n
        centre = (rate + Z95**2 / (2 * n)) / denominator
        half = Z95 * np.sqrt(rate * (1 - rate) / n + Z95**2 / (4 * n**2)) / denominator
    # the interval holds the rate (NaN stays NaN): rounding put 10 of 10's upper end at 1 - 1e-16
    return np.minimum(centre - half, rate), np.maximum(centre + half, rate)


def t_half_width(std: np.ndarray | float, n: np.ndarray | float) -> np.ndarray:
    """Half the width of the 95% t interval of a mean: t_{0.975, n-1} std / sqrt(n) (NaN for
    n < 2)."""
    std, n = np.asarray(std, dtype=float), np.asarray(n, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n >= 2, stdtrit(n - 1, 0.975) * std / np.sqrt(n), np.nan)


def mean_interval(values: np.ndarray) -> tuple[float, float, float, float]:
    """Mean, standard deviation and the 95% t interval of `values` (finite floats)."""
    if len(values) == 0:
        return (np.nan,) * 4
    mean = float(values.mean())
    if len(values) == 1:
        return mean, np.nan, np.nan, np.nan
    std = float(values.std(ddof=1))
    half = float(t_half_width(std, len(values)))
    return mean, std, mean - half, mean + half
