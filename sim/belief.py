"""The shared belief map B and the uncertainty map U.

B holds whether each cell is believed to burn and the fuel believed left. It starts from
the fire report (the ignition cells) and the fuel the ground station knows (each fuel
type's mean, the paper's "limited fuel" information). Each minute the cells the drones
captured take the truth; the rest keep their belief while believed-burning cells burn
their believed fuel and go out when it is gone.

U is in [0, 1]: a captured cell resets to 0; every other cell gains
``rate_per_min * exp(-d / length_m)``, d the distance to the nearest believed-burning cell,
so cells at the fire front grow uncertain fast and cells far out barely change.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import distance_transform_edt

from sim.fire import FireState
from sim.scenario import Scenario


@dataclass(frozen=True, slots=True)
class Belief:
    burning: np.ndarray  # bool (H, W)
    fuel: np.ndarray  # int16 (H, W), believed fuel left
    uncertainty: np.ndarray  # float (H, W) in [0, 1]

    def as_fire_state(self) -> FireState:
        """The belief as a fire state for the internal propagation model."""
        return FireState(self.burning.copy(), self.fuel.copy(), self.burning.copy())


def known_fuel(scenario: Scenario, true_fuel: np.ndarray) -> np.ndarray:
    """The fuel map the ground station knows: type means, or the truth if ``exact``."""
    if scenario.belief_fuel == "exact" or scenario.fuel_map is not None:
        return true_fuel.astype(np.int16, copy=True)
    means = np.array([round(t.mean) for t in scenario.fuel_types], dtype=np.int16)
    return means[scenario.fuel_type_map]


def initial_belief(scenario: Scenario, true_fuel: np.ndarray) -> Belief:
    fuel = known_fuel(scenario, true_fuel)
    burning = np.zeros(scenario.shape, dtype=bool)
    for r, c in scenario.fire.ignition:
        burning[r, c] = True
    return Belief(burning & (fuel > 0), fuel, np.zeros(scenario.shape))


def perfect_belief(truth: FireState, previous: Belief) -> Belief:
    """Belief equal to the truth (the paper's perfect-information assumption)."""
    return Belief(truth.burning.copy(), truth.fuel.copy(), np.zeros_like(previous.uncertainty))


def update_belief(
    belief: Belief, truth: FireState, observed: np.ndarray, scenario: Scenario
) -> Belief:
    """Fold one minute's observations into B and U (observed: bool mask of captured cells)."""
    alpha = scenario.fire.alpha
    fuel = np.where(belief.burning, np.maximum(belief.fuel - alpha, 0), belief.fuel)
    burning = belief.burning & (belief.fuel > 0)
    went_out = observed & burning & ~truth.burning
    burning = np.where(observed, truth.burning, burning)
    fuel = np.where(went_out & truth.ignited, 0, fuel).astype(np.int16)
    # a cell seen burning has fuel; keep the belief consistent with what was seen
    fuel = np.where(observed & truth.burning & (fuel <= 0), alpha, fuel).astype(np.int16)
    return Belief(burning, fuel, grow_uncertainty(belief.uncertainty, burning, observed, scenario))


def grow_uncertainty(
    u: np.ndarray, burning: np.ndarray, observed: np.ndarray, scenario: Scenario
) -> np.ndarray:
    spec = scenario.uncertainty
    if burning.any():
        d = distance_transform_edt(~burning) * scenario.cell_m
        inc = spec.rate_per_min * np.exp(-d / spec.length_m)
    else:
        inc = np.zeros_like(u)
    return np.where(observed, 0.0, np.minimum(1.0, u + inc))


def accuracy(belief_burning: np.ndarray, truth_burning: np.ndarray) -> tuple[float, float]:
    """(overall, burning): share of cells right, and IoU of believed and true burning cells."""
    overall = float(np.mean(belief_burning == truth_burning))
    union = np.count_nonzero(belief_burning | truth_burning)
    inter = np.count_nonzero(belief_burning & truth_burning)
    return overall, (float(inter / union) if union else 1.0)
