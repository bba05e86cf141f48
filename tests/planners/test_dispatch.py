"""Early dispatch: the regression on synthetic ring series and the thresholds."""

from __future__ import annotations

import numpy as np
import pytest

from planners.dispatch import DispatchConfig, EarlyDispatch, linear_regression


def view(t, history):
    class V:
        pass

    v = V()
    v.t = t
    v.ring_history = tuple(history)
    return v


def test_linear_regression_recovers_a_line_and_extrapolates_to_t120():
    t = np.array([15, 20, 25, 30, 35.0])
    r = 2.0 + 0.5 * t
    assert linear_regression(t, r, 120.0, np.random.default_rng(0)) == pytest.approx(62.0)


def test_linear_regression_is_robust_to_noise_and_short_series():
    rng = np.random.default_rng(0)
    t = np.arange(15, 80, 5.0)
    r = 3.0 + 0.3 * t + rng.normal(0, 0.5, len(t))
    assert linear_regression(t, r, 120.0, rng) == pytest.approx(39.0, abs=2.0)
    assert linear_regression(np.array([15.0]), np.array([4.0]), 120.0, rng) == 4.0


def test_dispatch_fires_once_past_the_time_and_ring_thresholds():
    cfg = DispatchConfig(time_threshold_min=25, ring_threshold_m=30, min_points=3)
    planner = EarlyDispatch(cfg, np.random.default_rng(0))
    growing = [(t, 0.4 * t) for t in range(15, 120, 5)]  # 48 m at t = 120
    calls = []
    for i in range(1, len(growing) + 1):
        t = growing[i - 1][0]
        calls.append((t, *planner.decide(view(t, growing[:i]))))
    fired = [t for t, ok, _ in calls if ok]
    assert fired == [30]  # 20 and 25 are not past 25 min; only once
    assert calls[3][2]["dispatch_predicted_ring_m"] == pytest.approx(48.0)


def test_dispatch_stays_quiet_for_a_contained_fire_and_between_drops():
    planner = EarlyDispatch(DispatchConfig(), np.random.default_rng(0))
    flat = [(t, 12.0 + 0.01 * t) for t in range(15, 120, 5)]
    assert not any(planner.decide(view(t, flat[: i + 1]))[0] for i, (t, _) in enumerate(flat))
    assert planner.decide(view(41, flat[:6])) == (False, {})


def test_regressors_plug_in():
    seen = []

    def constant(t, r, target, rng):
        seen.append(target)
        return 99.0

    planner = EarlyDispatch(DispatchConfig(), np.random.default_rng(0), regressor=constant)
    ok, info = planner.decide(view(40, [(30, 1.0), (35, 1.0), (40, 1.0)]))
    assert ok
    assert seen == [120.0]
    assert info["dispatch_predicted_ring_m"] == 99.0
