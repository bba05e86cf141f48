from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats as sps

from planners.experiments.stats import beats, mean_ci, welch

samples = st.lists(st.floats(-1e4, 1e4, allow_nan=False), min_size=2, max_size=30)


@given(samples)
@settings(max_examples=60, deadline=None)
def test_mean_ci_matches_scipy_t_interval(x: list[float]) -> None:
    mean, half = mean_ci(x)
    arr = np.asarray(x)
    sem = sps.sem(arr)
    assert float(mean) == pytest.approx(arr.mean(), abs=1e-9)
    if sem > 0:
        lo, hi = sps.t.interval(0.95, len(arr) - 1, loc=arr.mean(), scale=sem)
        assert float(half) == pytest.approx((hi - lo) / 2, rel=1e-9)


def test_mean_ci_along_an_axis_gives_one_band_per_column() -> None:
    rng = np.random.default_rng(0)
    curves = rng.normal(size=(20, 7))
    mean, half = mean_ci(curves, axis=0)
    for j in range(7):
        m, h = mean_ci(curves[:, j])
        assert mean[j] == pytest.approx(float(m))
        assert half[j] == pytest.approx(float(h))


def test_mean_ci_of_one_sample_has_no_interval() -> None:
    mean, half = mean_ci([3.0])
    assert float(mean) == 3.0
    assert np.isnan(half)


def test_paper_half_width_from_twenty_runs() -> None:
    """t_{0.975, 19} = 2.093: a half-width is 2.093 s / sqrt(20)."""
    x = np.r_[np.zeros(10), np.ones(10)]
    _, half = mean_ci(x)
    assert float(half) == pytest.approx(sps.t.ppf(0.975, 19) * x.std(ddof=1) / np.sqrt(20))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # scipy's precision warning on ties
@given(samples, samples)
@settings(max_examples=60, deadline=None)
def test_welch_matches_scipy(a: list[float], b: list[float]) -> None:
    ref = sps.ttest_ind(a, b, equal_var=False)
    if not np.isfinite(ref.statistic):
        return
    got = welch(a, b)
    assert got.t == pytest.approx(ref.statistic, rel=1e-7, abs=1e-9)
    assert got.p == pytest.approx(ref.pvalue, rel=1e-6, abs=1e-12)
    tiny = [v for v in (np.var(a), np.var(b)) if 0 < v < 1e-100]
    if not tiny:  # scipy squares the variance shares and underflows there; ours does not
        assert got.df == pytest.approx(ref.df, rel=1e-7)


def test_welch_on_constant_groups() -> None:
    assert welch([1.0, 1.0], [1.0, 1.0]).p == 1.0
    assert welch([1.0, 1.0], [2.0, 2.0]).p == 0.0
    assert welch([1.0, 1.0], [2.0, 2.0]).t < 0


def test_welch_needs_two_samples_per_group() -> None:
    with pytest.raises(ValueError, match="2 samples"):
        welch([1.0], [1.0, 2.0])


def test_beats_needs_the_right_direction_and_significance() -> None:
    low = [1.0, 2.0, 1.5, 1.2, 1.8]
    high = [10.0, 11.0, 10.5, 9.8, 10.2]
    assert beats(low, high)
    assert not beats(high, low)
    assert beats(high, low, lower_is_better=False)
    assert not beats(low, [1.1, 2.1, 1.4, 1.3, 1.7])  # not significant
    assert not beats([1.0], high)  # too few runs
