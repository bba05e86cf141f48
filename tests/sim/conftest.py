from __future__ import annotations

import numpy as np
import pytest

from sim.scenario import load_case
from sim.world import FireModel, World


@pytest.fixture(scope="session")
def case1():
    return load_case(1, "moderate")


@pytest.fixture(scope="session")
def world1(case1):
    return World.create(case1, seed=0)


@pytest.fixture
def calm_q():
    """q for a uniform p = 0.2 from every neighbour on a 12 x 12 grid."""
    return np.full((8, 12, 12), 0.8)


def model_for(scenario, seed=0) -> FireModel:
    return World.create(scenario, seed).model
