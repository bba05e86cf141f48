"""Shared fixtures: Case 1 and hand-built fire maps."""

from __future__ import annotations

import numpy as np
import pytest

from sim.scenario import load_case
from sim.world import World


@pytest.fixture(scope="session")
def case1():
    return load_case(1, "moderate")


@pytest.fixture(scope="session")
def grown_fire():
    """A rapid Case 1 fire after 90 unsuppressed minutes (about 500 burning cells)."""
    world = World.create(load_case(1, "rapid"), 3)
    state = world.model.propagate(world.ignition(), 0, 90, np.random.default_rng(0))
    return world, state
