"""Action-space restriction set sizes and geometry."""

from __future__ import annotations

import numpy as np
import pytest

from planners.asr import ASRConfig, action_ids, admitted_cells, decode
from sim.drops import Drop


def test_asr1_admits_every_burning_cell_cutting_the_space_by_90_to_95_percent(case1, grown_fire):
    _, state = grown_fire
    cells = admitted_cells(state.burning, case1, ASRConfig(method=1), np.random.default_rng(0))
    ids = action_ids(cells, case1)
    full = case1.rows * case1.cols * len(case1.suppression.drops)
    assert len(cells) == state.burning.sum()
    assert 0.90 <= 1 - len(ids) / full <= 0.97


def test_asr2_keeps_the_furthest_tenth_and_cuts_99_percent(case1, grown_fire):
    _, state = grown_fire
    cells = admitted_cells(state.burning, case1, ASRConfig(method=2), np.random.default_rng(0))
    n = int(state.burning.sum())
    assert len(cells) == int(np.ceil(n * 0.1))
    full = case1.rows * case1.cols * len(case1.suppression.drops)
    assert 1 - len(action_ids(cells, case1)) / full >= 0.99
    origin = np.asarray(case1.fire_origin)
    dist = np.hypot(*(np.argwhere(state.burning) - origin).T)
    admitted = np.hypot(*(cells - origin).T)
    assert admitted.min() >= np.sort(dist)[-len(cells)]


def test_asr2_widening_draws_as_many_cells_from_a_wider_exterior(case1, grown_fire):
    _, state = grown_fire
    cfg = ASRConfig(method=2, widening=2.0)
    a = admitted_cells(state.burning, case1, cfg, np.random.default_rng(1))
    b = admitted_cells(state.burning, case1, cfg, np.random.default_rng(2))
    narrow = admitted_cells(state.burning, case1, ASRConfig(method=2), np.random.default_rng(0))
    assert len(a) == len(b) == len(narrow)
    assert {tuple(c) for c in a} != {tuple(c) for c in b}


def test_asr3_keeps_asr2_cells_in_the_arcs_of_the_head_and_the_compound(case1):
    burning = np.zeros(case1.shape, bool)
    burning[45:55, 30:70] = True  # a long fire: a west end and an east end
    burning[20:25, 48:52] = True  # a northern tongue
    rng = np.random.default_rng(0)
    two = admitted_cells(burning, case1, ASRConfig(method=2, quantile=80), rng)
    three = admitted_cells(burning, case1, ASRConfig(method=3, quantile=80), rng)
    assert 0 < len(three) < len(two)
    assert {tuple(c) for c in three} <= {tuple(c) for c in two}


def test_action_ids_round_trip_to_drops(case1):
    ids = action_ids(np.array([[3, 7], [99, 0]]), case1)
    assert len(ids) == 2 * len(case1.suppression.drops)
    assert decode(int(ids[0]), case1) == Drop(3, 7, 0)
    assert decode(int(ids[-1]), case1) == Drop(99, 0, len(case1.suppression.drops) - 1)


def test_bad_asr_config_is_rejected():
    with pytest.raises(ValueError, match="method"):
        ASRConfig(method=4)
