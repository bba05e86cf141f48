"""Early dispatch (Algorithm 5): the ring of the belief sampled every d_T minutes, the
regression, the thresholds, and the thresholds' derivation from the unsuppressed rings."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources

import numpy as np
import pytest

from planners.dispatch import DispatchConfig, EarlyDispatch, linear_regression
from planners.experiments.rings import derive, first_flag
from sim.metrics import ring_radius_m
from sim.scenario import Scenario, load_case


@dataclass
class _Belief:
    burning: np.ndarray


@dataclass
class _View:
    t: int
    scenario: Scenario
    belief: _Belief
    dispatch_t: int | None = None  # set by the episode once dispatch is called


def ring_map(scenario: Scenario, radius_m: float) -> np.ndarray:
    """A burning ring around the fire origin whose ring radius is about ``radius_m``."""
    rows, cols = np.indices(scenario.shape)
    r0, c0 = scenario.fire_origin
    d = np.hypot(rows - r0, cols - c0) * scenario.cell_m
    return np.abs(d - radius_m) < scenario.cell_m


@pytest.fixture(scope="module")
def case1():
    return load_case(1, "moderate")


def views(scenario, radius_of_t, minutes):
    return [_View(t, scenario, _Belief(ring_map(scenario, radius_of_t(t)))) for t in minutes]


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


def test_the_ring_of_the_belief_is_sampled_when_t_mod_d_T_is_zero(case1):
    planner = EarlyDispatch(DispatchConfig(sample_every_min=5), np.random.default_rng(0))
    for v in views(case1, lambda t: 4.0 + 0.5 * t, range(31)):
        planner.decide(v)
    assert [t for t, _ in planner.history] == [0, 5, 10, 15, 20, 25, 30]
    for t, r in planner.history:
        assert r == pytest.approx(ring_radius_m(ring_map(case1, 4.0 + 0.5 * t),
                                                case1.fire_origin, case1.cell_m))


def test_dispatch_fires_once_past_the_time_and_ring_thresholds(case1):
    cfg = DispatchConfig(time_threshold_min=25, ring_threshold_m=30, min_points=3,
                         sample_every_min=5)
    planner = EarlyDispatch(cfg, np.random.default_rng(0))
    calls, dispatch_t = [], None
    for v in views(case1, lambda t: 4.0 + 0.4 * t, range(120)):
        v.dispatch_t = dispatch_t  # as the episode tells it
        calls.append((v.t, *planner.decide(v)))
        dispatch_t = v.t if calls[-1][1] and dispatch_t is None else dispatch_t
    fired = [t for t, ok, _ in calls if ok]
    assert fired == [30]  # t = 25 is not past 25 min; only once
    info = dict(calls[30][2])
    assert info["dispatch_recommended"] and info["dispatch_predicted_ring_m"] > 30


def test_a_minute_decided_again_replaces_its_sample_and_may_fire_again(case1):
    cfg = DispatchConfig(time_threshold_min=25, ring_threshold_m=30, min_points=3,
                         sample_every_min=5)
    planner = EarlyDispatch(cfg, np.random.default_rng(0))
    for v in views(case1, lambda t: 4.0 + 0.4 * t, range(30)):
        planner.decide(v)
    (guessed,) = views(case1, lambda t: 4.0 + 0.4 * t, [30])
    assert planner.decide(guessed)[0]
    (again,) = views(case1, lambda t: 60.0, [30])  # the same minute, another belief
    fired, _ = planner.decide(again)
    assert fired  # not yet called: the episode had not taken the first decision
    assert [t for t, _ in planner.history] == [0, 5, 10, 15, 20, 25, 30]
    assert planner.history[-1][1] == pytest.approx(
        ring_radius_m(ring_map(case1, 60.0), case1.fire_origin, case1.cell_m))


def test_dispatch_stays_quiet_for_a_contained_fire_and_between_samples(case1):
    planner = EarlyDispatch(DispatchConfig(), np.random.default_rng(0))
    out = [planner.decide(v) for v in views(case1, lambda t: 12.0, range(120))]
    assert not any(ok for ok, _ in out)
    assert out[41] == (False, {})


def test_regressors_plug_in(case1):
    seen = []

    def constant(t, r, target, rng):
        seen.append((tuple(t), target))
        return 99.0

    planner = EarlyDispatch(DispatchConfig(time_threshold_min=5), np.random.default_rng(0),
                            regressor=constant)
    results = [planner.decide(v) for v in views(case1, lambda t: 3.0, range(11))]
    assert results[10][0] and results[10][1]["dispatch_predicted_ring_m"] == 99.0
    assert seen == [((0.0, 5.0, 10.0), 120.0)]


def test_the_shipped_thresholds_are_the_derived_ones():
    data = resources.files("sim").joinpath("data")
    derived = tomllib.loads(data.joinpath("dispatch-rings.toml").read_text())
    cfg = DispatchConfig()
    assert cfg.ring_threshold_m == derived["ring_threshold_m"]
    assert cfg.time_threshold_min == derived["time_threshold_min"]
    assert cfg.sample_every_min == derived["sample_every_min"]
    # as in the paper, an unattacked moderate fire does not trigger dispatch
    assert derived["spreads"]["moderate"]["unsuppressed_flagged_share"] == 0.0
    assert derived["spreads"]["ultrarapid"]["unsuppressed_flagged_share"] >= 0.5


def test_the_derivation_is_reproducible_and_follows_its_definition():
    a = derive(1, 4, ("moderate", "ultrarapid"))
    b = derive(1, 4, ("moderate", "ultrarapid"))
    assert a == b
    assert a["ring_threshold_m"] >= a["spreads"]["moderate"]["ring_at_horizon_p95_m"]
    minutes = np.array([0, 5, 10, 15])
    pred = np.array([[np.nan, np.nan, 70.0, 80.0], [np.nan, np.nan, 10.0, 80.0]])
    np.testing.assert_array_equal(first_flag(minutes, pred, 59.0, 10.0), [15.0, 15.0])
    assert np.isnan(first_flag(minutes, pred, 99.0, 0.0)).all()
