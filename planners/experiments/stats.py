"""Means with Student-t 95 % confidence intervals, and Welch's t-test, as the paper reports.

- :func:`mean_ci`: mean and half-width ``t_{(1+c)/2, n-1} s / sqrt(n)`` (``s`` the sample
  standard deviation), along an axis, so one function serves the tables (one number per
  cell) and the figures (one band per minute). Half-width NaN for n < 2.
- :func:`welch`: Welch's unequal-variance t statistic, its Welch-Satterthwaite degrees of
  freedom and the two-sided p-value (the same as ``scipy.stats.ttest_ind(equal_var=False)``).
- :func:`beats`: a method beats a baseline when its mean is better and Welch's two-sided
  p-value is below α (the paper's bold).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats as sps

__all__ = ["Welch", "beats", "mean_ci", "welch"]


def mean_ci(
    samples: np.ndarray | Sequence[float], confidence: float = 0.95, axis: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """(mean, half-width of the ``confidence`` interval) along ``axis``; NaNs are ignored."""
    x = np.asarray(samples, dtype=float)
    n = np.sum(~np.isnan(x), axis=axis)
    with warnings.catch_warnings():  # empty or one-sample columns give NaN, as documented
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(x, axis=axis) if x.size else np.full(np.shape(n), np.nan)
        sd = np.nanstd(x, axis=axis, ddof=1) if x.size else np.full(np.shape(n), np.nan)
        crit = sps.t.ppf(0.5 + confidence / 2.0, np.maximum(n - 1, 1))
        half = np.where(n >= 2, crit * sd / np.sqrt(n), np.nan)
    return mean, half


@dataclass(frozen=True)
class Welch:
    t: float
    df: float
    p: float  # two-sided


def welch(a: Sequence[float], b: Sequence[float]) -> Welch:
    """Welch's t-test of mean(a) - mean(b); needs two samples on each side."""
    x = np.asarray(a, dtype=float)
    y = np.asarray(b, dtype=float)
    if len(x) < 2 or len(y) < 2:
        raise ValueError(f"Welch's test needs >= 2 samples per group, got {len(x)} and {len(y)}")
    vx = x.var(ddof=1) / len(x)
    vy = y.var(ddof=1) / len(y)
    diff = float(x.mean() - y.mean())
    se2 = vx + vy
    if se2 == 0.0:  # both groups constant: certain if they differ, no evidence if not
        return Welch(
            float(np.copysign(np.inf, diff)) if diff else 0.0, np.nan, 0.0 if diff else 1.0
        )
    t = diff / float(np.sqrt(se2))
    wx, wy = vx / se2, vy / se2  # shares of the variance: no underflow on tiny variances
    df = float(1.0 / (wx**2 / (len(x) - 1) + wy**2 / (len(y) - 1)))
    p = float(2.0 * sps.t.sf(abs(t), df))
    return Welch(t, df, p)


def beats(
    method: Sequence[float],
    baseline: Sequence[float],
    alpha: float = 0.05,
    lower_is_better: bool = True,
) -> bool:
    """True when ``method`` is better than ``baseline`` with two-sided Welch p < ``alpha``."""
    if len(method) < 2 or len(baseline) < 2:
        return False
    test = welch(method, baseline)
    better = test.t < 0 if lower_is_better else test.t > 0
    return bool(better and test.p < alpha)
