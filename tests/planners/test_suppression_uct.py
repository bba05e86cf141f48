"""The compiled suppression search is MCTS over SuppressionModel, draw for draw."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from planners.asr import decode
from planners.mcts import MCTS, MCTSConfig
from planners.suppression import SuppressionConfig, SuppressionModel, SuppressionPlanner
from planners.suppression_uct import CompiledSearch, SearchTables
from sim.belief import Belief
from sim.drops import Drop
from sim.episode import View


def _models(world, state, reward, companions=(), seed=11, depth=2, t=90, **changes):
    """Two equal models of one decision (the same seed: the same futures and references)."""
    cfg = SuppressionConfig(reward=reward, mcts=MCTSConfig(150, None, depth), **changes)
    model = world.model.frozen(t)
    made = []
    for _ in range(2):
        rng = np.random.default_rng(seed)
        made.append((SuppressionModel(world.scenario, model, state, t, 2, cfg, rng,
                                      companions=companions), rng))
    return cfg, made


def _both(world, state, reward, companions=(), **changes):
    cfg, ((ref, ref_rng), (model, rng)) = _models(world, state, reward, companions, **changes)
    _, expected = MCTS(ref, cfg.mcts, ref_rng).search(ref.root())
    search = CompiledSearch(SearchTables.of(model), cfg.mcts, rng)
    search.run(cfg.mcts.iterations // 3)
    search.run(cfg.mcts.iterations - cfg.mcts.iterations // 3)  # in two chunks
    return expected, search.info(0.0), ref_rng, rng


def _same(expected, got, ref_rng, rng):
    assert np.array_equal(got.actions, expected.actions)
    assert np.array_equal(got.visits, expected.visits)
    assert np.array_equal(got.q, expected.q)  # the same floats, not merely close
    assert got.iterations == expected.iterations and got.depth == expected.depth
    assert rng.bit_generator.state == ref_rng.bit_generator.state  # the same draws


@pytest.mark.parametrize("reward", ["ldm", "gdm"])
def test_the_compiled_search_has_the_python_searchs_root_statistics(grown_fire, reward):
    world, state = grown_fire
    _same(*_both(world, state, reward))


def test_a_second_helicopters_search_stamps_the_first_drop_as_the_python_search_does(
    grown_fire,
):
    world, state = grown_fire
    burning = np.argwhere(state.burning)
    first = Drop(int(burning[0][0]), int(burning[0][1]), 1)  # a line drop on the fire
    expected, got, ref_rng, rng = _both(world, state, "ldm", companions=(first,))
    _same(expected, got, ref_rng, rng)


def test_one_future_and_a_deeper_search_are_searched_alike(grown_fire):
    world, state = grown_fire
    _same(*_both(world, state, "ldm", futures=1, depth=3))


def test_the_tables_list_the_models_actions_and_reference_sums(grown_fire):
    world, state = grown_fire
    _, ((model, _), _) = _models(world, state, "ldm")
    tables = SearchTables.of(model)
    for d in range(2):
        listed = tables.actions[d, : tables.n_actions[d]]
        assert np.array_equal(listed, model.actions_at(d))
        k = len(listed) // 2
        drop = decode(int(listed[k]), world.scenario)
        assert np.array_equal(tables.ref_sum[d, :, k], model.reference_sums(d, drop))


def test_immediate_suppression_is_left_to_the_python_search(grown_fire):
    world, state = grown_fire
    _, ((model, _), _) = _models(world, state, "immediate")
    with pytest.raises(ValueError, match="compiled search serves"):
        SearchTables.of(model)


def test_fractional_resources_are_refused(grown_fire):
    world, state = grown_fire
    _, ((model, _), _) = _models(world, state, "ldm")
    model.scenario = dataclasses.replace(world.scenario,
                                         resources=world.scenario.resources + 0.5)
    with pytest.raises(ValueError, match="whole-number resources"):
        SearchTables.of(model)


class _Ticks:
    """A clock that advances one second at every reading."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        self.now += 1.0
        return self.now


def test_a_time_limit_stops_the_compiled_search_between_chunks(grown_fire):
    world, state = grown_fire
    cfg = SuppressionConfig(mcts=MCTSConfig(1000, 3.0, 2))
    planner = SuppressionPlanner(world.scenario, cfg, np.random.default_rng(0), clock=_Ticks())
    belief = Belief(state.burning, state.fuel, np.zeros(world.scenario.shape))
    view = View(t=90, scenario=world.scenario, belief=belief, drones=None,
                model=world.model.frozen(90), helicopters=1, next_drop_t=92, ring_history=(),
                pending_drops=())
    drops, info = planner.plan(view, 1)
    assert len(drops) == 1
    assert 0 < info["suppression_iterations"] < 1000

