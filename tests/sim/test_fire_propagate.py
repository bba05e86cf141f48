"""sim.fire.propagate: many minutes in one compiled call, the same draws as step."""

from __future__ import annotations

import numpy as np

from sim import fire
from sim.drops import Drop, suppression_for
from sim.scenario import load_case
from sim.world import World


def test_propagate_matches_repeated_steps_with_suppression_in_the_first_minute():
    sc = load_case(1, "moderate")
    world = World.create(sc, 0)
    state = world.model.propagate(world.ignition(), 0, 20, np.random.default_rng(0))
    q = world.model.q(20)
    sup = suppression_for([Drop(50, 52, 1)], sc)
    rng = np.random.default_rng(5)
    expected = fire.step(state, q, 1, rng, sup)
    for _ in range(7):
        expected = fire.step(expected, q, 1, rng)
    got = fire.propagate(state, q, 1, 8, np.random.default_rng(5), sup)
    np.testing.assert_array_equal(got.burning, expected.burning)
    np.testing.assert_array_equal(got.fuel, expected.fuel)
    np.testing.assert_array_equal(got.ignited, expected.ignited)
    batch = fire.propagate(state.batch(3), q, 1, 8, np.random.default_rng(5), sup)
    assert batch.burning.shape == (3, *sc.shape)
    assert (
        state.burning.sum()
        == world.model.propagate(world.ignition(), 0, 20, np.random.default_rng(0)).burning.sum()
    )
